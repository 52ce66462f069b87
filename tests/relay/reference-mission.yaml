# The relay's reference mission (tests/relay): two robots' keyframes, map summaries that supersede each
# other, odometry whose deadline Earth can never meet (dropped at the first hop), and occupancy-grid change
# sets big enough to queue, through the paper's three hops with a contact window every 300 s.
mission: relay-reference
relay:
  time_scale: 30
  csv_period_s: 10
  dds_deadline_s: 120
  end_s: 600
  hops:
    - {name: cave_surface, rate_bps: 250000, framing: rtps_udp_ipv4}
    - {name: surface_orbiter, rate_bps: 521000, framing: ccsds_prox1, contacts: {period_s: 300, windows: [[60, 240]]}}
    - {name: orbiter_earth, rate_bps: 256000, delay_s: 180, framing: ccsds_tm_rs}
  classes:
    keyframe: {priority: 0}
    map_summary: {priority: 1, deadline_s: 2000, supersede: true}
    odometry: {priority: 2, deadline_s: 30, supersede: true}
    og_changes: {priority: 3}
  load:
    - {class: keyframe, robot_id: 1, start_s: 1, every_s: 5, count: 20, bytes: 1768}
    - {class: keyframe, robot_id: 2, start_s: 3, every_s: 5, count: 20, bytes: 1768}
    - {class: map_summary, robot_id: 0, start_s: 10, every_s: 5, count: 4, bytes: 17068}
    - {class: odometry, robot_id: 1, start_s: 2, every_s: 10, count: 10, bytes: 52}
    - {class: og_changes, robot_id: 1, start_s: 5, every_s: 20, count: 5, bytes: 200000}
