mission: two-robot-explore
duration_s: 150
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: 23, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100}   # 0.25 Mbit/s per robot, the paper's upper link
gmm: {components: 100, max_iterations: 30}
keyframes: {lambda: 0.6}
grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10.0, record_own_only: false}
camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true}
planner:
  budget: 200                # the benchmarked planning cycle (docs/benchmarks.md)
  horizon: 6.0
  robot_radius: 0.4          # inter-robot cylinders: robots keep 0.8 m apart
  robot_height: 0.6
  activation_radius: 12.0
  max_cylinders: 8
  collision_radius: 0.5      # clearance to the grid's occupied voxels
  unknown: free
  lead_s: 0.3
robots:
  - id: 1
    start_transform: [3.88, 0.91, -0.13, 0.0, 0.0, 0.2]
    input: {kind: explore, start: [3.88, 0.91, -0.13, 0.2], rate_hz: 10, duration_s: 90, time_scale: 1.0}
    planner: {priority: 0, seed: 11}
  - id: 2
    start_transform: [0.0, 0.0, 0.0, 0.0, 0.0, 0.23]
    input: {kind: explore, start: [0.0, 0.0, 0.0, 0.23], rate_hz: 10, duration_s: 90, time_scale: 1.0}
    planner: {priority: 1, seed: 22}
