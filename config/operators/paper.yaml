# dualarm operator script (docs/skeleton-stream.md, "Operator scripts"): the paper's session
# (Sec. V.D, Figs. 11, 12, 23). The operator steps up, kicks the left leg to start, demonstrates
# the object's motion with both hands (translations in a few directions, two rotations), brings
# the hands together to pause, moves while paused (the controller must ignore it), spreads the
# hands far apart to go home and resume, moves more, spreads the hands again to release, stands.
# K: the tracker's frame (Kinect camera space): x to the operator's right, y up, z away from the
# camera. Lengths [m], times [s], angles [deg] (rotation vectors in K).
rate_hz: 30
seed: 7
noise_m: 0.004
dropout: {probability: 0.01, max_frames: 2}
latency_s: 0.04
stance: {p_KP_K: [0.0, 0.0, 2.4], height_m: 1.75}
body_id: 1
steps:
  - {action: stand, duration_s: 2.0}
  - {action: kick_left, duration_s: 0.8, amplitude_m: 0.35}                  # start
  - {action: stand, duration_s: 1.0}
  - {action: move_hands, duration_s: 1.5, transition_s: 0.8}                 # take the holding posture
  - {action: move_hands, duration_s: 3.0, translation_m: [0.10, 0.0, 0.0]}   # to the right
  - {action: move_hands, duration_s: 3.0, translation_m: [0.0, 0.08, 0.0]}   # up
  - {action: move_hands, duration_s: 3.0, translation_m: [-0.05, 0.0, -0.10]}  # left, toward the camera
  - {action: move_hands, duration_s: 3.0, rotation_deg: [0, 0, 20]}          # tilt (about the view axis)
  - {action: move_hands, duration_s: 3.0, rotation_deg: [0, -25, 0]}         # turn about the vertical
  - {action: hold, duration_s: 1.0}
  - {action: hands_together, duration_s: 1.5}                                # pause
  - {action: move_hands, duration_s: 3.0, transition_s: 0.6, translation_m: [0.10, 0.05, 0.0]}  # paused: ignored
  - {action: hands_apart, duration_s: 1.5, width_m: 1.5}                     # home / resume
  - {action: move_hands, duration_s: 1.5, transition_s: 0.8}                 # holding posture again
  - {action: move_hands, duration_s: 3.0, translation_m: [-0.10, 0.0, 0.05]}
  - {action: move_hands, duration_s: 3.0, translation_m: [0.0, -0.05, 0.0], rotation_deg: [0, 0, -15]}
  - {action: hold, duration_s: 1.0}
  - {action: hands_apart, duration_s: 1.5, width_m: 1.5}                     # release
  - {action: stand, duration_s: 2.0}
