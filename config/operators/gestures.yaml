# dualarm operator script (docs/skeleton-stream.md): each gesture once, clearly, with standing
# pauses between: start (left leg kick), pause (hands together), home / release (hands far apart).
rate_hz: 30
seed: 11
noise_m: 0.004
latency_s: 0.04
stance: {p_KP_K: [0.0, 0.0, 2.4], height_m: 1.75}
steps:
  - {action: stand, duration_s: 2.0}
  - {action: kick_left, duration_s: 0.8, amplitude_m: 0.35}
  - {action: stand, duration_s: 2.0}
  - {action: hands_together, duration_s: 1.5}
  - {action: stand, duration_s: 2.0}
  - {action: hands_apart, duration_s: 1.5, width_m: 1.5}
  - {action: stand, duration_s: 2.0}
