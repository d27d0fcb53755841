left:
  position: [0.8, 0.2, 1.3]
  rpy_deg: [0, 0, 0]
