# The paper's headline bottleneck alone: one 0.25 Mbit/s magneto-inductive hop (cave -> surface), DDS framing.
mission: relay-headline-bottleneck
relay:
  csv_period_s: 3600
  hops:
    - {name: cave_surface, rate_bps: 250000, framing: rtps_udp_ipv4}
