left: {position: [0, 0, 0], rpy_deg: [0, 0, 0], quaternion_wxyz: [1, 0, 0, 0]}
right: {position: [0, 0, 0], rpy_deg: [0, 0, 0]}
