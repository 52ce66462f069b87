# A fault test mission (tests/multihost, labels fault and multihost): one robot and the mothership in their own
# network namespaces (speleo-netns.sh up spl124 10.77.124 ...), discovery through the discovery server in the
# bridge namespace; the test takes robot 1's link down for 60 s once it has published a few keyframes.
# The test stops the mission (SIGTERM to speleo-mission) once the mothership holds every keyframe.
mission: multihost-outage
duration_s: 240
stop_when_settled: false
stop_timeout_s: 10
world: procedural:seed=7
dds:
  domain_id: 124
  transport: udp
  discovery: {server: "10.77.124.1:11811", server_id: 0}
hosts:
  discovery: {address: 10.77.124.1, netns: spl124-br}
  robot1: {address: 10.77.124.11, netns: spl124-robot1}
  mothership: {address: 10.77.124.20, netns: spl124-mothership}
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
        - [15.69, 2.79, -0.44]
        - [19.46, 3.97, -0.82]
        # ... and back, facing the other way, then out again: a flight long enough (about 40 s) that the
        # robot keeps publishing keyframes during the outage the test starts a few keyframes in.
        - [15.69, 2.79, -0.44, 3.37]
        - [11.80, 1.99, 0.02]
        - [7.82, 1.59, 0.05]
        - [3.88, 0.91, -0.13]
        - [0.00, 0.00, 0.00, 0.23]
        - [3.88, 0.91, -0.13]
        - [7.82, 1.59, 0.05]
