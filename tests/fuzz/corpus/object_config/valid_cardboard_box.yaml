# dualarm object file (docs/grasp-physics.md). Frame O: origin at the container's
# centre, z up, y the squeeze axis (left contact on +y). Lengths [m], masses [kg].
name: cardboard_box
mass_kg: 0.506
com_m: [0, 0, 0]
inertia_kg_m2: {xx: 0.012891929561923338, yy: 0.010992923633042294, zz: 0.014466286255836272, xy: 0, xz: 0, yz: 0}
contacts:
  left: {point_m: [0, 0.1765, 0], normal: [0, 1, 0]}
  right: {point_m: [0, -0.1765, 0], normal: [0, -1, 0]}
stiffness_curve:  # [penetration_m, force_n]
  - [0, 0]
  - [0.002, 8]
  - [0.004, 18]
  - [0.006, 30]
  - [0.008, 45]
  - [0.01, 65]
  - [0.012, 90]
  - [0.015, 135]
  - [0.018, 185]
damping_n_s_m: 40
friction_mu: 0.8
pad_radius_m: 0.03
support_points_m:
  - [0.13, 0.16, -0.125]
  - [-0.13, 0.16, -0.125]
  - [-0.13, -0.16, -0.125]
  - [0.13, -0.16, -0.125]
