# A fault test mission (tests/multihost, labels fault and multihost): two robots and the mothership in their
# own network namespaces (speleo-netns.sh up spl128 10.77.128 ...), discovery through the discovery server in
# the bridge namespace; the test takes robot 1's link down for 60 s once it has published a few keyframes.
# Every participant's lease (dds.lease_duration_s, the discovery server's too) is 90 s, longer than the
# outage: nobody drops anybody, and the reliable writers' queues hold what the link cannot carry and drain
# when it is back (the mothership and robot 2 both read robot 1's keyframes).
# The test stops the mission (SIGTERM to speleo-mission) once the mothership holds every keyframe and robot 2
# has applied every one of robot 1's.
mission: multihost-outage-within-lease
duration_s: 240
stop_when_settled: false
stop_timeout_s: 10
world: procedural:seed=7
dds:
  domain_id: 128
  transport: udp
  discovery: {server: "10.77.128.1:11811", server_id: 0}
  peer_stall_timeout_s: 10
  lease_duration_s: 90
hosts:
  discovery: {address: 10.77.128.1, netns: spl128-br}
  robot1: {address: 10.77.128.11, netns: spl128-robot1}
  robot2: {address: 10.77.128.12, netns: spl128-robot2}
  mothership: {address: 10.77.128.20, netns: spl128-mothership}
link_budget: {bytes_per_period: 2500, period_ms: 100, pacing: {unit: datagram, datagram_mtu_bytes: 800}}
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
  - id: 2
    start_transform: [33.69, 13.78, -0.74, 0.0, 0.0, -3.0]
    input:
      kind: flight
      rate_hz: 10
      waypoints:
        - [33.69, 13.78, -0.74, -3.0]
        - [29.77, 13.22, -0.97]
        - [26.37, 11.18, -0.80]
