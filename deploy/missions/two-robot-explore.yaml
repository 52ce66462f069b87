# Two robots that explore the project's procedural cave (procedural:seed=7) by themselves (issue 8, §2.2):
# each plans at 1 Hz with MCTS over 2 s motion primitives and the CSQMI reward on its own local occupancy
# grid (rebuilt from its own and its peer's keyframe GMMs), shares its committed trajectory on
# speleo/trajectories and keeps out of a higher-ranked peer's way (priority: lower first, then robot id).
#
# Both start near the cave mouth on the main tunnel's axis, 4 m apart, facing in: robot 1 ahead (it ranks
# first and ignores robot 2), robot 2 behind it. Start transforms are the start poses, so each map frame
# sits where its robot starts; peers' keyframes and trajectories move between them with T_ij (eq. 1).
# Each robot explores for 90 s of team time, then stops; DIR/robots/<id>/ gets stats.json (its `explore`
# section: plans, failures, trajectories, inter-robot rejections, closest approach, distance flown),
# flown.csv (its poses in the mission frame, 10 Hz) and its grid.
#
# Run: speleo-mission run deploy/missions/two-robot-explore.yaml --output out/explore
# On a slow or shared machine, slow the team clock down (time_scale: 0.5 runs 90 s of flight in 180 s).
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
  stagger: true              # plan in turn: robot 1 at 0.0, robot 2 at 0.5 s of each 1 s team period
robots:
  - id: 1
    start_transform: [3.88, 0.91, -0.13, 0.0, 0.0, 0.2]
    input: {kind: explore, start: [3.88, 0.91, -0.13, 0.2], rate_hz: 10, duration_s: 90, time_scale: 1.0}
    planner: {priority: 0, seed: 11}
  - id: 2
    start_transform: [0.0, 0.0, 0.0, 0.0, 0.0, 0.23]
    input: {kind: explore, start: [0.0, 0.0, 0.0, 0.23], rate_hz: 10, duration_s: 90, time_scale: 1.0}
    planner: {priority: 1, seed: 22}
