# The OG baseline on the main mission's flight (issue 7 item 3): the same two robots, cave, camera and link
# budget as two-robot-cave.yaml, but each robot raytraces every depth frame into its own 0.1 m log-odds map
# and publishes each frame's change set (8 n + 24 bytes per chunk on speleo/og_changes) instead of GMM
# keyframes. About 17 MB per robot: at 0.25 Mbit/s the links need ~10 minutes to drain (measured: 628 s;
# docs/evaluation.md "End to end over DDS"), hence duration_s.
#
# Run: speleo-mission run deploy/missions/two-robot-cave-og.yaml --output out/mission-og
#      (--method om for OctoMap change sets), then compare with the offline flight:
#      speleo-bench evaluate --mission deploy/missions/two-robot-cave-og.yaml --run out/mission-og \
#        --resolutions 0.1 --output out/mission-og-eval
mission: two-robot-cave-og
duration_s: 1200
method: og
baseline: {resolution: 0.1}
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: 21, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100}   # 0.25 Mbit/s per robot (the paper's upper link); pacing is for keyframes only
gmm: {components: 100, max_iterations: 30}
keyframes: {lambda: 0.6}
grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10.0, record_own_only: false}
camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true}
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
        - [20.98, 5.27, -0.81]
        - [17.64, 3.16, -0.69]
        - [15.69, 2.79, -0.44]
