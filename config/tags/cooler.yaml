# dualarm tag layout (docs/vision.md). Frame O: the object's; per plane z_P = normal (outward),
# y_P = up projected onto the plane, x_P = y_P x z_P. Tag size = edge of the black square [m];
# center_m = tag centre on the plane (x_P, y_P) [m].
object: cooler
family: tag36h11
planes:
  - name: left
    contact: left
    origin_m: [0, 0.16, 0]
    normal: [0, 1, 0]
    up: [0, 0, 1]
    half_extent_m: [0.1, 0.1]
    albedo: 0.85
    target: {id: 0, size_m: 0.05, center_m: [0, 0]}
    support:
      - {id: 1, size_m: 0.035, center_m: [-0.06, 0.06]}
      - {id: 2, size_m: 0.035, center_m: [0.06, 0.06]}
      - {id: 3, size_m: 0.035, center_m: [0.06, -0.06]}
      - {id: 4, size_m: 0.035, center_m: [-0.06, -0.06]}
  - name: right
    contact: right
    origin_m: [0, -0.16, 0]
    normal: [0, -1, 0]
    up: [0, 0, 1]
    half_extent_m: [0.1, 0.1]
    albedo: 0.85
    target: {id: 10, size_m: 0.05, center_m: [0, 0]}
    support:
      - {id: 11, size_m: 0.035, center_m: [-0.06, 0.06]}
      - {id: 12, size_m: 0.035, center_m: [0.06, 0.06]}
      - {id: 13, size_m: 0.035, center_m: [0.06, -0.06]}
      - {id: 14, size_m: 0.035, center_m: [-0.06, -0.06]}
