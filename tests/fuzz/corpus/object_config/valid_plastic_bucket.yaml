# dualarm object file (docs/grasp-physics.md). Frame O: origin at the container's
# centre, z up, y the squeeze axis (left contact on +y). Lengths [m], masses [kg].
name: plastic_bucket
mass_kg: 1.08
com_m: [0, 0, 0]
inertia_kg_m2: {xx: 0.025596, yy: 0.025596, zz: 0.034992, xy: 0, xz: 0, yz: 0}
contacts:
  left: {point_m: [0, 0.18, 0], normal: [-0.05220846848393198, 0.9961969233988566, -0.0697564737441253]}
  right: {point_m: [0, -0.18, 0], normal: [0, -0.9975640502598242, -0.0697564737441253]}
stiffness_curve:  # [penetration_m, force_n]
  - [0, 0]
  - [0.001, 8]
  - [0.002, 20]
  - [0.004, 50]
  - [0.006, 90]
  - [0.008, 140]
  - [0.01, 200]
damping_n_s_m: 80
friction_mu: 0.6
pad_radius_m: 0.03
support_points_m:
  - [0.1, 0.1, -0.15]
  - [-0.1, 0.1, -0.15]
  - [-0.1, -0.1, -0.15]
  - [0.1, -0.1, -0.15]
