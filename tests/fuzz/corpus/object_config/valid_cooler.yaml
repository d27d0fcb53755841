# dualarm object file (docs/grasp-physics.md). Frame O: origin at the container's
# centre, z up, y the squeeze axis (left contact on +y). Lengths [m], masses [kg].
name: cooler
mass_kg: 1.34
com_m: [0, 0, 0]
inertia_kg_m2: {xx: 0.036941410852713186, yy: 0.04536782945736435, zz: 0.04725110077519381, xy: 0, xz: 0, yz: 0}
contacts:
  left: {point_m: [0, 0.16, 0], normal: [0, 1, 0]}
  right: {point_m: [0, -0.16, 0], normal: [0, -1, 0]}
stiffness_curve:  # [penetration_m, force_n]
  - [0, 0]
  - [5e-04, 10]
  - [0.001, 25]
  - [0.002, 60]
  - [0.003, 105]
  - [0.004, 155]
  - [0.005, 210]
damping_n_s_m: 150
friction_mu: 0.6
pad_radius_m: 0.03
support_points_m:
  - [0.18, 0.14, -0.15]
  - [-0.18, 0.14, -0.15]
  - [-0.18, -0.14, -0.15]
  - [0.18, -0.14, -0.15]
