# The dashboard's browser test (browser_test.sh): two robots in the project's own procedural cave fly a few
# metres each (robot 1 in from the mouth, robot 2 back towards it from 16 m in), publishing real keyframe GMMs
# on DDS domain 70 to the mothership speleo-mission starts, which fuses and exports them every second.
mission: dashboard-test
duration_s: 90
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: 70, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100}
gmm: {components: 100, max_iterations: 25}
keyframes: {lambda: 0.6}
grid: {size_m: [24, 24, 10], resolution: 0.25, max_range: 10.0, record_own_only: false}
camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true}
mothership: {export_period_s: 1, octomap_resolution: 0.25, ply_points: 40000}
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
  - id: 2
    start_transform: [15.69, 2.79, -0.44, 0.0, 0.0, -2.9]
    input:
      kind: flight
      rate_hz: 10
      waypoints:
        - [15.69, 2.79, -0.44, -2.9]
        - [11.80, 1.99, 0.02]
        - [7.82, 1.59, 0.05]
