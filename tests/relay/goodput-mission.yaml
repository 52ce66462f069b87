# A saturated hop in real time (tests/relay/dds/relay_goodput_test.cpp): one 0.25 Mbit/s hop with DDS
# framing, 12 MB of occupancy-grid change sets offered from t = 10 s against 9 MB of capacity until the end
# (300 s), at 20x real time (15 s of wall time).
mission: relay-goodput
relay:
  time_scale: 20
  csv_period_s: 10
  dds_deadline_s: 60
  end_s: 300
  hops:
    - {name: saturated, rate_bps: 250000, framing: rtps_udp_ipv4}
  classes:
    og_changes: {priority: 3}
  load:
    - {class: og_changes, robot_id: 1, start_s: 10, every_s: 10, count: 6, bytes: 2000000}
