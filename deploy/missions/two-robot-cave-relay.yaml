# The two-robot mission with the whole chain behind the mothership: relay (cave -> surface -> orbiter -> Earth)
# and the Earth station, on a mission clock 10x faster than real time (relay: section, relay/README.md).
# Run: speleo-mission run deploy/missions/two-robot-cave-relay.yaml --output out/mission-relay
# Outputs beside the mission's: DIR/relay/ (summary.json, hop-<name>.csv, PNG plots) and DIR/earth/.
mission: two-robot-cave-relay
duration_s: 60
stop_when_settled: true
stop_timeout_s: 10
world: procedural:seed=7
dds: {domain_id: 22, transport: udp}
link_budget: {bytes_per_period: 3125, period_ms: 100}   # 0.25 Mbit/s per robot, the paper's upper link
gmm: {components: 100, max_iterations: 30}
keyframes: {lambda: 0.6}
grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10.0, record_own_only: false}
camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true}
# The mothership offers each fused keyframe and, every 3 s of wall time (30 mission seconds), the whole map.
mothership: {summary_period_s: 3}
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
relay:
  time_scale: 10
  csv_period_s: 10
  hops:
    - {name: cave_surface, rate_bps: 250000, framing: rtps_udp_ipv4}
    - {name: surface_orbiter, rate_bps: 521000, framing: ccsds_prox1}
    - {name: orbiter_earth, rate_bps: 256000, delay_s: 30, framing: ccsds_tm_rs}   # light time shortened for a quick demo (paper: 3-22 min)
