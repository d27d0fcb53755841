left:
  position: [0.8, 0.2, 1.3]
  quaternion_wxyz: [0, 0, 0.7, 0.7]
right:
  position: [0.8, -0.2, 1.3]
  rpy_deg: [90, 0, 180]
