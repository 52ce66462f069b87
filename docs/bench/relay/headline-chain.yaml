# The paper's whole chain (§3): cave -> surface 0.25 Mbit/s, surface -> orbiter 0.521 Mbit/s for 8 minutes per
# sol (Proximity-1 framing), orbiter -> Earth 0.256 Mbit/s (Mars Odyssey, TM + Reed-Solomon) + 3 min light time.
mission: relay-headline-chain
relay:
  with_cave: true
  csv_period_s: 3600
