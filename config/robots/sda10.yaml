# Motoman SDA10: the built-in model of dualarm (control::sda10_params()) written out by
# dualarm::config::robot_to_yaml and annotated by hand. Loading this file gives sda10_params() to
# 1e-12 in every number (tests/config/test_robot_config.cpp). Format and conventions:
# docs/robot-model.md.
#
# Source: axis directions and signs from ROS-Industrial's motoman_sda10f_support URDF (Yaskawa's
# joint convention), derived from its joint origins and axes; link lengths of the SDA10:
# shoulders at (0.1, +-0.265, 1.2) m, upper arm 0.36 m, forearm 0.36 m, wrist centre to flange
# 0.155 m.
#
# Convention:
#  - base frame B: origin on the floor on the torso axis, x forward, y to the robot's left, z up;
#  - q = 0: both arms straight out sideways at shoulder height (left along +y, right along -y);
#  - every joint is described at q = 0 by its unit axis and one point on it, both in B (the
#    product-of-exponentials model of control/robot_model.hpp);
#  - right arm = mirror image of the left through the x-z plane: point (x, -y, z) and
#    axis = -M * axis_left with M = diag(1, -1, 1), so q_right = q_left with torso -> -torso gives
#    the mirrored pose;
#  - lengths [m], angles [deg], velocities [deg/s]; rpy_deg is R = Rz(yaw) Ry(pitch) Rx(roll).
name: motoman_sda10
joints:  # exactly 15, order: torso, left s l e u r b t, right s l e u r b t
  - name: torso       # rotates the whole upper body about the vertical
    axis: [0, 0, 1]
    point: [0, 0, 0]
    limits_deg: [-170, 170]
    velocity_limit_deg_s: 130
  - name: left_s      # S: shoulder, about the lateral axis through the shoulder
    axis: [0, 1, 0]
    point: [0.1, 0.265, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 170
  - name: left_l      # L: shoulder, vertical at q = 0; +L swings the arm forward
    axis: [0, 0, -1]
    point: [0.1, 0.265, 1.2]
    limits_deg: [-110, 110]
    velocity_limit_deg_s: 170
  - name: left_e      # E: upper-arm roll (the redundant 7th joint)
    axis: [0, 1, 0]
    point: [0.1, 0.265, 1.2]
    limits_deg: [-170, 170]
    velocity_limit_deg_s: 170
  - name: left_u      # U: elbow, vertical at q = 0, 0.36 m out (upper arm)
    axis: [0, 0, 1]
    point: [0.1, 0.625, 1.2]
    limits_deg: [-135, 135]
    velocity_limit_deg_s: 170
  - name: left_r      # R: forearm roll
    axis: [0, -1, 0]
    point: [0.1, 0.625, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 200
  - name: left_b      # B: wrist bend, vertical at q = 0, 0.36 m further (forearm)
    axis: [0, 0, 1]
    point: [0.1, 0.985, 1.2]
    limits_deg: [-110, 110]
    velocity_limit_deg_s: 200
  - name: left_t      # T: flange roll; the flange is 0.155 m beyond the wrist centre
    axis: [0, 1, 0]
    point: [0.1, 0.985, 1.2]
    limits_deg: [-180, 180]
    velocity_limit_deg_s: 400
  - name: right_s     # the right arm mirrors the left (see the header)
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
# Home: elbows bent 88 deg below the shoulders, pads facing each other across the mid-plane,
# 0.40 m apart, 0.55 m in front of the torso axis, 1.0 m high (docs/robot-model.md).
home_deg: [0, 24.3, 27.6, -0.5, -87.7, -0.3, -64.7, 113.8, 24.3, 27.6, -0.5, -87.7, -0.3, -64.7, 113.8]
# Flange frames F at q = 0: z_F out of the flange along the arm (left +y, right -y), x_F forward.
flange:  # flange pose at q = 0 in B
  left: {position: [0.1, 1.14, 1.2], rpy_deg: [-90, 0, 0]}
  right: {position: [0.1, -1.14, 1.2], rpy_deg: [90, 0, 0]}
# Tool T: ATI Mini45 (15.7 mm) on an adapter plate plus the rubber pad; the pad centre 75 mm
# out along z_F, axes parallel to F.
tool:  # contact pad in the flange frame
  left: {position: [0, 0, 0.075], rpy_deg: [0, 0, 0]}
  right: {position: [0, 0, 0.075], rpy_deg: [0, 0, 0]}
# Camera C: on the side of the wrist, 70 mm off the flange axis along x_F, looking along z_F,
# tilted 10 deg (about y_F) toward the axis so that the pad and what lies before it are in view.
camera:  # camera optical frame (z forward, x right, y down) in the flange frame
  left: {position: [0.07, 0, 0], rpy_deg: [0, -10, 0]}
  right: {position: [0.07, 0, 0], rpy_deg: [0, -10, 0]}
# Wrist cameras: pinhole intrinsics [px] (pixel centres at integers, OpenCV's convention) and
# OpenCV's distortion k1 k2 p1 p2 k3. 640 x 480 with f = 550 px: 60.4 x 47.1 deg field of view.
camera_intrinsics:
  left: {image_px: [640, 480], focal_px: [550, 550], principal_px: [319.5, 239.5], distortion: [0, 0, 0, 0, 0]}
  right: {image_px: [640, 480], focal_px: [550, 550], principal_px: [319.5, 239.5], distortion: [0, 0, 0, 0, 0]}
