# Two robots in the project's own seeded procedural cave (procedural:seed=7: nothing to download).
# Robot 1 enters at the cave mouth and flies 20 m in along the main tunnel; robot 2 starts 38 m in and flies
# back towards it. Their views overlap in the middle (x ~ 10..25 m); each sees one end the other never does,
# so each robot's final grid holds peer-only observations there.
#
# Frames: waypoints and start transforms are in the mission frame (the simulated world's). Each robot's map
# frame sits at its start transform (here: its first waypoint, facing along its first leg), so the two
# map frames differ by ~38 m and ~180 degrees of yaw; peers' keyframes are moved between them with
# T_ij = T_i^-1 T_j (the paper's eq. 1).
#
# Run: speleo-mission run deploy/missions/two-robot-cave.yaml --output out/mission
mission: two-robot-cave
duration_s: 60
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: 20, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100, pacing: true}   # 0.25 Mbit/s per robot (the paper's upper link), keyframes paced (qos::LinkPacer)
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
