left:
  position: [0.8, 0.2, 1.3]
  rpy_deg: [-90, 0, 180]
right:
  position: [0.8, -0.2, 1.3]
  rpy_deg: [90, 0, 180]
