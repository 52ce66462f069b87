# The multi-host test mission (tests/multihost, label multihost): two robots, mothership, relay and Earth
# station, each in its own network namespace (deploy/netns/speleo-netns.sh up spl120 10.77.120 ...), robots on
# 0.25 Mbit/s tbf-shaped links, discovery through the Fast DDS discovery server in the bridge namespace.
# The test stops the mission (SIGTERM to speleo-mission) once the mothership holds every keyframe.
mission: multihost-chain
duration_s: 240
stop_when_settled: false
stop_timeout_s: 10
world: procedural:seed=7
dds:
  domain_id: 120
  transport: udp
  discovery: {server: "10.77.120.1:11811", server_id: 0}
hosts:
  discovery: {address: 10.77.120.1, netns: spl120-br}
  robot1: {address: 10.77.120.11, netns: spl120-robot1}
  robot2: {address: 10.77.120.12, netns: spl120-robot2}
  mothership: {address: 10.77.120.20, netns: spl120-mothership}
  relay: {address: 10.77.120.30, netns: spl120-relay}
  earth: {address: 10.77.120.40, netns: spl120-earth}
# 200 kbit/s of keyframes under the links' 250 kbit/s: odometry, status, heartbeats and acknowledgements
# travel outside the flow controller.
link_budget: {bytes_per_period: 2500, period_ms: 100}
gmm: {components: 100, max_iterations: 30}
keyframes: {lambda: 0.6}
grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10.0, record_own_only: false}
camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true}
mothership: {export_period_s: 1, summary_period_s: 0}
robots:
  - id: 1
    start_transform: [0.0, 0.0, 0.0, 0.0, 0.0, 0.23]
    input:
      kind: flight
      rate_hz: 10
      waypoints:
        - [0.00, 0.00, 0.00, 0.23]
        - [3.88, 0.91, -0.13]
        - [7.82, 1.59, 0.05]
        - [11.80, 1.99, 0.02]
  - id: 2
    start_transform: [33.69, 13.78, -0.74, 0.0, 0.0, -3.0]
    input:
      kind: flight
      rate_hz: 10
      waypoints:
        - [33.69, 13.78, -0.74, -3.0]
        - [29.77, 13.22, -0.97]
        - [26.37, 11.18, -0.80]
        - [23.70, 8.20, -0.75]
relay:
  time_scale: 10
  csv_period_s: 10
  hops:
    - {name: cave_surface, rate_bps: 250000, framing: rtps_udp_ipv4}
    - {name: surface_orbiter, rate_bps: 521000, framing: ccsds_prox1}
    - {name: orbiter_earth, rate_bps: 256000, delay_s: 20, framing: ccsds_tm_rs}
