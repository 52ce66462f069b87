# One robot (robot 1 of two-robot-cave.yaml) alone in the seeded procedural cave: the one-core benchmark
# ("a robot keeps up with 10 Hz depth frames at 320x240 on one core", docs/benchmarks.md):
#   taskset -c 0 speleo-mission run deploy/missions/one-robot-cave.yaml --output out/one-core
# The launcher and the robot inherit the affinity; the robot's stats.json reports per-frame wall and CPU
# time, frames late, and its CPU share (utime + stime over wall).
mission: one-robot-cave
duration_s: 120
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: 55, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100}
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
