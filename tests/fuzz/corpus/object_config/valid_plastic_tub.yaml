# dualarm object file (docs/grasp-physics.md). Frame O: origin at the container's
# centre, z up, y the squeeze axis (left contact on +y). Lengths [m], masses [kg].
name: plastic_tub
mass_kg: 0.622
com_m: [0, 0, 0]
inertia_kg_m2: {xx: 0.014058467701266395, yy: 0.011532037539574852, zz: 0.019046986471053823, xy: 0, xz: 0, yz: 0}
contacts:
  left: {point_m: [0, 0.1775, 0], normal: [0, 0.9961946980917455, -0.08715574274765817]}
  right: {point_m: [0, -0.1775, 0], normal: [0, -0.9961946980917455, -0.08715574274765817]}
stiffness_curve:  # [penetration_m, force_n]
  - [0, 0]
  - [0.002, 10]
  - [0.004, 25]
  - [0.006, 45]
  - [0.008, 70]
  - [0.01, 100]
  - [0.012, 135]
  - [0.014, 175]
damping_n_s_m: 40
friction_mu: 0.6
pad_radius_m: 0.03
support_points_m:
  - [0.12, 0.14, -0.1]
  - [-0.12, 0.14, -0.1]
  - [-0.12, -0.14, -0.1]
  - [0.12, -0.14, -0.1]
