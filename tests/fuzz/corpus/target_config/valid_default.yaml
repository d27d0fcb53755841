# An example target pair for dualarm (format: docs/robot-model.md, "Target files"): the tool
# (contact pad) poses of the built-in SDA10 at its home configuration, moved 6 cm forward (+x) and
# 10 cm up (+z) in the base frame B, orientation unchanged. Reachable from home. Home tool poses
# from control::forward_kinematics at sda10_params().q_home (`dualarm kinematics --q ... --json`):
# left [0.5498648291596375, 0.20019085823517208, 1.0001481265359926], right [0.5498648291596375, -0.20019085823517208, 1.0001481265359926] [m].
#
# position [m] in B; the rotation as a unit quaternion [w, x, y, z] (R_BT). The pads face each
# other: z_T of the left pad points along -y (toward the right pad), of the right along +y.
left:
  position: [0.6098648291596376, 0.20019085823517208, 1.1001481265359927]
  quaternion_wxyz: [0.5000858328193619, 0.5005361870066322, 0.49978359093270863, -0.4995938826133021]
right:
  position: [0.6098648291596376, -0.20019085823517208, 1.1001481265359927]
  quaternion_wxyz: [0.5000858328193619, -0.5005361870066322, 0.49978359093270863, 0.4995938826133021]
