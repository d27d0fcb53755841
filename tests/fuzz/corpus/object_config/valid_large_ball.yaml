# dualarm object file (docs/grasp-physics.md). Frame O: origin at the container's
# centre, z up, y the squeeze axis (left contact on +y). Lengths [m], masses [kg].
name: large_ball
mass_kg: 0.167
com_m: [0, 0, 0]
inertia_kg_m2: {xx: 0.0031049753333333334, yy: 0.0031049753333333334, zz: 0.0031049753333333334, xy: 0, xz: 0, yz: 0}
contacts:
  left: {point_m: [0, 0.167, 0], normal: [0, 1, 0]}
  right: {point_m: [0, -0.167, 0], normal: [0, -1, 0]}
stiffness_curve:  # [penetration_m, force_n]
  - [0, 0]
  - [0.004, 8]
  - [0.008, 20]
  - [0.012, 38]
  - [0.016, 65]
  - [0.02, 100]
damping_n_s_m: 10
friction_mu: 0.9
pad_radius_m: 0.03
support_points_m:
  - [0.03, 0.03, -0.167]
  - [-0.03, 0.03, -0.167]
  - [-0.03, -0.03, -0.167]
  - [0.03, -0.03, -0.167]
