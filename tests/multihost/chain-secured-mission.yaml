# The multi-host chain of chain-mission.yaml with DDS Security on (tests/multihost, labels multihost and
# security): two robots, mothership, relay and Earth station, each in its own network namespace
# (speleo-netns.sh up spl125 10.77.125 ...), robots on 0.25 Mbit/s tbf-shaped links. Fast DDS 2.9.1 cannot
# secure a discovery server (deploy/security/README.md), so the participants find each other through their
# initial peers (every host's address) instead. Every process has its own identity from the PKI the runner
# makes; robot topics are bound to the robots' partitions.
mission: multihost-chain-secured
duration_s: 240
stop_when_settled: false
stop_timeout_s: 10
world: procedural:seed=7
dds:
  domain_id: 125
  transport: udp
  initial_peers: [10.77.125.11, 10.77.125.12, 10.77.125.20, 10.77.125.30, 10.77.125.40]
  initial_peers_range: 2       # one participant per host here (the relay host runs a few: they find each other)
  peers_by_role: true          # robots never discover the relay chain: no handshakes of theirs on the robots' links
  security: {enabled: true}   # no folder: speleo-mission makes the mission PKI in DIR/pki
hosts:
  robot1: {address: 10.77.125.11, netns: spl125-robot1}
  robot2: {address: 10.77.125.12, netns: spl125-robot2}
  mothership: {address: 10.77.125.20, netns: spl125-mothership}
  relay: {address: 10.77.125.30, netns: spl125-relay}
  earth: {address: 10.77.125.40, netns: spl125-earth}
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
