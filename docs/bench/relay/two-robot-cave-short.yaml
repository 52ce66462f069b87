# deploy/missions/two-robot-cave.yaml shortened for the relay headline at 0.025 m (docs/benchmarks.md):
# each robot flies only the first leg of its flight (robot 1: 0 -> 3.9 m into the cave; robot 2: its first
# 3.9 m back towards it), since `speleo-bench evaluate --mission` at 0.025 m costs about 2.5 s of CPU per
# frame. Everything else is the full mission's.
mission: two-robot-cave-short
duration_s: 60
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: 20, transport: udp}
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
  - id: 2
    start_transform: [33.69, 13.78, -0.74, 0.0, 0.0, -3.0]
    input:
      kind: flight
      rate_hz: 10
      waypoints:
        - [33.69, 13.78, -0.74, -3.0]
        - [29.77, 13.22, -0.97]
