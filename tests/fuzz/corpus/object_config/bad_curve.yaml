# An example object file for dualarm (format: docs/grasp-physics.md). Load it with
# dualarm::config::load_object_file(); every field is checked and an error names the file and
# the field, e.g. "example.yaml: contacts.left.normal: must be a unit vector (|v| = 2.000000)".
#
# Frame O: any frame fixed to the object; the built-ins use the container's centre, z_O up when
# it stands on the table and y_O along the squeeze axis with the left pad's contact on +y_O.
# Units: metres, kilograms, newtons, seconds. Numbers must be plain (not quoted) and finite;
# unknown and duplicate keys are errors.

name: shoe_box_with_loads     # identifier (non-empty)
mass_kg: 0.45                 # the container alone [kg], > 0 (loads below come on top)
com_m: [0, 0, -0.01]          # its centre of mass in O [m]
# Inertia about that centre of mass, in O [kg m^2]: symmetric, positive definite, principal
# moments satisfying the triangle inequality.
inertia_kg_m2: {xx: 0.0062, yy: 0.0048, zz: 0.0075, xy: 0, xz: 0, yz: 0}

# The two contact surfaces as planes: a point on each and its unit OUTWARD normal, in O.
# left = where the left pad presses, right = where the right pad presses.
contacts:
  left: {point_m: [0, 0.16, 0], normal: [0, 1, 0]}
  right: {point_m: [0, -0.16, 0], normal: [0, -1, 0]}

# Normal force of ONE contact against penetration (paper Fig. 16): 2 to 16 points
# [penetration_m, force_n], the first [0, 0], penetrations strictly increasing, forces
# non-decreasing, the last segment rising (it is extrapolated past the end).
stiffness_curve:
  - [0, 0]
  - [0.002, 6]
  - [0.001, 20]
  - [0.010, 60]
  - [0.015, 130]
damping_n_s_m: 30             # normal damping of each pad contact [N s/m], >= 0
friction_mu: 0.7              # pad-object Coulomb coefficient, > 0
pad_radius_m: 0.03            # contact pad disc radius [m], > 0 (optional, default 0.03)

# 1 to 4 points of the object that rest on the table, in O [m]; the lowest ones touch it.
support_points_m:
  - [0.12, 0.14, -0.06]
  - [-0.12, 0.14, -0.06]
  - [-0.12, -0.14, -0.06]
  - [0.12, -0.14, -0.06]

# Optional: a load fixed inside (a point mass folded into mass, COM and inertia).
fixed_mass: {mass_kg: 0.5, position_m: [0, 0.08, -0.05]}

# Optional: a load that rolls loose inside along one axis, between two compliant walls.
sliding_mass:
  mass_kg: 0.3                # [kg], > 0
  axis: [0, 1, 0]             # unit direction of travel in O
  center_m: [0, 0, -0.03]     # centre of its travel in O [m]
  half_travel_m: 0.08         # free travel either side of the centre [m], > 0
  wall_stiffness_n_m: 20000   # wall contact stiffness [N/m], > 0
  restitution: 0.3            # coefficient of restitution of a wall impact, in (0, 1]
  damping_n_s_m: 0.5          # rolling resistance along the axis [N s/m], >= 0
