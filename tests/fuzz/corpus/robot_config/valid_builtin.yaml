# dualarm robot model (format: docs/robot-model.md). Lengths [m], angles [deg].
name: motoman_sda10
joints:  # order: torso, left s l e u r b t, right s l e u r b t; axis and point at q = 0 in B
  - name: torso
    axis: [0, 0, 1]
    point: [0, 0, 0]
    limits_deg: [-170, 170]
    velocity_limit_deg_s: 130
  - name: left_s
    axis: [0, 1, 0]
    point: [0.1, 0.265, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 170
  - name: left_l
    axis: [0, 0, -1]
    point: [0.1, 0.265, 1.2]
    limits_deg: [-110, 110]
    velocity_limit_deg_s: 170
  - name: left_e
    axis: [0, 1, 0]
    point: [0.1, 0.265, 1.2]
    limits_deg: [-170, 170]
    velocity_limit_deg_s: 170
  - name: left_u
    axis: [0, 0, 1]
    point: [0.1, 0.625, 1.2]
    limits_deg: [-135, 135]
    velocity_limit_deg_s: 170
  - name: left_r
    axis: [0, -1, 0]
    point: [0.1, 0.625, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 200
  - name: left_b
    axis: [0, 0, 1]
    point: [0.1, 0.985, 1.2]
    limits_deg: [-110, 110]
    velocity_limit_deg_s: 200
  - name: left_t
    axis: [0, 1, 0]
    point: [0.1, 0.985, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 400
  - name: right_s
    axis: [0, 1, 0]
    point: [0.1, -0.265, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 170
  - name: right_l
    axis: [0, 0, 1]
    point: [0.1, -0.265, 1.2]
    limits_deg: [-110, 110]
    velocity_limit_deg_s: 170
  - name: right_e
    axis: [0, 1, 0]
    point: [0.1, -0.265, 1.2]
    limits_deg: [-170, 170]
    velocity_limit_deg_s: 170
  - name: right_u
    axis: [0, 0, -1]
    point: [0.1, -0.625, 1.2]
    limits_deg: [-135, 135]
    velocity_limit_deg_s: 170
  - name: right_r
    axis: [0, -1, 0]
    point: [0.1, -0.625, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 200
  - name: right_b
    axis: [0, 0, -1]
    point: [0.1, -0.985, 1.2]
    limits_deg: [-110, 110]
    velocity_limit_deg_s: 200
  - name: right_t
    axis: [0, 1, 0]
    point: [0.1, -0.985, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 400
home_deg: [0, 24.3, 27.6, -0.5, -87.7, -0.3, -64.7, 113.8, 24.3, 27.6, -0.5, -87.7, -0.3, -64.7, 113.8]
flange:  # flange pose at q = 0 in B
  left: {position: [0.1, 1.14, 1.2], rpy_deg: [-90, 0, 0]}
  right: {position: [0.1, -1.14, 1.2], rpy_deg: [90, 0, 0]}
tool:  # contact pad in the flange frame
  left: {position: [0, 0, 0.075], rpy_deg: [0, 0, 0]}
  right: {position: [0, 0, 0.075], rpy_deg: [0, 0, 0]}
camera:  # camera optical frame (z forward, x right, y down) in the flange frame
  left: {position: [0.07, 0, 0], rpy_deg: [0, -10, 0]}
  right: {position: [0.07, 0, 0], rpy_deg: [0, -10, 0]}
