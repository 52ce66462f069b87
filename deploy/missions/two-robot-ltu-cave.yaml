# Two robots in the LTU cave world (Gazebo SDF, ../shared/data/caves/ltu_cave_world/cave_world1.world,
# outside data: the tests skip this mission when the folder is absent). skip_missing loads the tiles that are
# present when a model is missing. Waypoints are interior points of the world with >= 1 m clearance
# (speleo::sim::sample_interior_points, seed 3) joined by unobstructed legs: robot 1 flies west along the
# gallery at y ~ 20, robot 2 comes down from the north-west branch and flies east, overlapping robot 1
# around x ~ -34..-29.
#
# Run: speleo-mission run deploy/missions/two-robot-ltu-cave.yaml --output out/ltu
mission: two-robot-ltu-cave
duration_s: 90
stop_when_settled: true
world: ../../../shared/data/caves/ltu_cave_world/cave_world1.world   # from this file's folder
skip_missing: true
dds: {domain_id: 21, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100}
gmm: {components: 100, max_iterations: 30}
keyframes: {lambda: 0.6}
grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10.0}
camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true}
robots:
  - id: 1
    start_transform: [-18.76, 18.35, 1.95, 0.0, 0.0, 2.69]
    input:
      kind: flight
      rate_hz: 10
      waypoints:
        - [-18.76, 18.35, 1.95, 2.69]
        - [-22.23, 20.03, 1.20]
        - [-25.70, 20.31, 1.65]
        - [-29.03, 20.18, 1.77]
        - [-32.64, 19.58, 2.93]
        - [-33.83, 19.46, 2.44]
  - id: 2
    start_transform: [-46.77, 26.29, 1.07, 0.0, 0.0, -1.05]
    input:
      kind: flight
      rate_hz: 10
      waypoints:
        - [-46.77, 26.29, 1.07, -1.05]
        - [-44.97, 23.17, 1.96]
        - [-42.27, 20.47, 2.57]
        - [-38.89, 19.37, 1.78]
        - [-36.64, 18.54, 2.34]
        - [-33.83, 19.46, 2.44]
        - [-29.03, 20.18, 1.77]
