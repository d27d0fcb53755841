# dualarm operator script (docs/skeleton-stream.md): each gesture's near miss, none of which
# should be recognised: a small kick (0.08 m), hands together only briefly (0.3 s), hands close
# but not touching (0.25 m apart), hands spread only 0.9 m.
rate_hz: 30
seed: 13
noise_m: 0.004
latency_s: 0.04
stance: {p_KP_K: [0.0, 0.0, 2.4], height_m: 1.75}
steps:
  - {action: stand, duration_s: 2.0}
  - {action: kick_left, duration_s: 0.8, amplitude_m: 0.08}          # too small a kick
  - {action: stand, duration_s: 2.0}
  - {action: hands_together, duration_s: 0.3, transition_s: 0.25}     # together too briefly
  - {action: stand, duration_s: 2.0}
  - {action: hands_together, duration_s: 1.5, gap_m: 0.25}           # close, not together
  - {action: stand, duration_s: 2.0}
  - {action: hands_apart, duration_s: 1.5, width_m: 0.9}             # not far enough apart
  - {action: stand, duration_s: 2.0}
