# Relay tests (issue 6): link model, scheduler, discrete-event vs real-time agreement, Earth station.
