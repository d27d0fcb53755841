# dualarm operator script (docs/skeleton-stream.md): tracking loss during teleoperation. After the
# start kick the operator moves the object, is occluded for 0.3 s (same body id, shorter than the
# 500 ms loss timeout), walks out of view for 1.5 s (the tracker then reports a new body id), comes
# back with low-confidence tracking for 1 s, moves again, releases and stands.
rate_hz: 30
seed: 17
noise_m: 0.004
dropout: {probability: 0.02, max_frames: 3}
latency_s: 0.04
stance: {p_KP_K: [0.0, 0.0, 2.4], height_m: 1.75}
steps:
  - {action: stand, duration_s: 2.0}
  - {action: kick_left, duration_s: 0.8, amplitude_m: 0.35}
  - {action: move_hands, duration_s: 1.5, transition_s: 0.8}
  - {action: move_hands, duration_s: 2.0, translation_m: [0.08, 0.0, 0.0]}
  - {action: lost, duration_s: 0.3, new_body: false}                  # brief occlusion
  - {action: move_hands, duration_s: 2.0, translation_m: [0.0, 0.05, 0.0]}
  - {action: lost, duration_s: 1.5}                                   # out of view: lost
  - {action: low_confidence, duration_s: 1.0, confidence: 0.1}
  - {action: move_hands, duration_s: 2.0, translation_m: [-0.08, -0.05, 0.0]}
  - {action: hands_apart, duration_s: 1.5, width_m: 1.5}
  - {action: stand, duration_s: 2.0}
