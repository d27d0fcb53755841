# The operator of `dualarm sim` (the paper's whole scenario, Sec. V.D): built into the binary, and
# the default of --operator. Times run from the moment the robot holds the object at home (state
# ready). Format: docs/skeleton-stream.md, "Operator scripts". K is the tracker's frame (Kinect
# camera space: x to the camera's left = the operator's right, y up, z away from the camera).
rate_hz: 30
seed: 7
noise_m: 0.004
dropout: {probability: 0.01, max_frames: 2}
latency_s: 0.04
stance: {p_KP_K: [0.0, 0.0, 2.4], height_m: 1.75}
steps:
  - {action: stand, duration_s: 1.0}
  - {action: move_hands, duration_s: 1.5, transition_s: 0.8}          # hands up into the holding posture
  - {action: kick_left, duration_s: 0.8}                              # start: teleoperation
  - {action: hold, duration_s: 1.0}
  - {action: move_hands, duration_s: 3.0, translation_m: [0.08, 0.0, 0.0]}     # to the operator's right
  - {action: move_hands, duration_s: 3.0, translation_m: [0.0, 0.06, -0.05]}   # up and towards the tracker
  - {action: move_hands, duration_s: 3.0, rotation_deg: [0, 20, 0]}            # turn about the vertical
  - {action: hold, duration_s: 1.0}
  - {action: hands_together, duration_s: 1.5}                         # pause
  - {action: move_hands, duration_s: 2.0, translation_m: [-0.10, 0.0, 0.0]}    # moving while paused: ignored
  - {action: kick_left, duration_s: 0.8}                              # resume
  - {action: hold, duration_s: 0.5}
  - {action: move_hands, duration_s: 3.0, translation_m: [0.05, -0.04, 0.0], rotation_deg: [0, -20, 0]}
  - {action: hold, duration_s: 1.0}
  - {action: hands_apart, duration_s: 1.5}                            # home
  - {action: stand, duration_s: 6.0}
  - {action: hands_apart, duration_s: 1.5}                            # release (at home)
  - {action: stand, duration_s: 7.0}
  - {action: kick_left, duration_s: 0.8}                              # exit
  - {action: stand, duration_s: 2.0}
