mission: fuzz-small
duration_s: 5
world: procedural:seed=1,length=30
dds: {domain_id: 139, transport: shm}
robots:
  - id: 3
    start_transform: [0, 0, 0, 0, 0, 0]
    link_budget: {bytes_per_period: 1000, period_ms: 50}
    input: {kind: flight, rate_hz: 5, waypoints: [[0, 0, 0], [2, 0, 0, 0.5]]}
mothership: {enabled: true}
