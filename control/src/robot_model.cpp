#include <dualarm/control/robot_model.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace dualarm::control {
namespace {

constexpr double deg(double d) { return d * std::numbers::pi / 180.0; }

bool finite(const Vector3d& v) { return v.allFinite(); }

std::optional<ConfigError> check_rotation(const Matrix3d& R, const std::string& field) {
  if (!R.allFinite()) return ConfigError{field, "rotation has a non-finite entry"};
  if ((R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6)
    return ConfigError{field, "rotation is not orthonormal (R^T R != I within 1e-6)"};
  if (std::abs(R.determinant() - 1.0) > 1e-6)
    return ConfigError{field, "rotation has determinant != +1 (a reflection)"};
  return std::nullopt;
}

std::optional<ConfigError> check_transform(const Transform& X, const std::string& field) {
  if (auto e = check_rotation(X.R, field + ".rotation")) return e;
  if (!finite(X.p)) return ConfigError{field + ".position", "position has a non-finite entry"};
  return std::nullopt;
}

}  // namespace

std::optional<ConfigError> validate(const RobotModelParams& params) {
  for (int i = 0; i < kNumJoints; ++i) {
    const auto& j = params.joints[static_cast<std::size_t>(i)];
    const std::string f = "joints[" + std::to_string(i) + "]";
    if (!finite(j.h_B)) return ConfigError{f + ".axis", "axis has a non-finite entry"};
    if (std::abs(j.h_B.norm() - 1.0) > 1e-6)
      return ConfigError{f + ".axis", "axis is not a unit vector (|h| = " + std::to_string(j.h_B.norm()) + ")"};
    if (!finite(j.p_B)) return ConfigError{f + ".point", "point has a non-finite entry"};
    if (!std::isfinite(j.lower_rad) || !std::isfinite(j.upper_rad))
      return ConfigError{f + ".limits", "position limits must be finite"};
    if (!(j.lower_rad < j.upper_rad)) return ConfigError{f + ".limits", "lower limit must be below upper limit"};
    if (!std::isfinite(j.velocity_max_rad_s) || !(j.velocity_max_rad_s > 0.0))
      return ConfigError{f + ".velocity_limit", "velocity limit must be positive and finite"};
    const double q = params.q_home[i];
    if (!std::isfinite(q) || q < j.lower_rad || q > j.upper_rad)
      return ConfigError{"home[" + std::to_string(i) + "]", "home configuration outside the joint limits"};
  }
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm_index(arm));
    const std::string side = arm_name(arm);
    if (auto e = check_transform(params.X_BF0[a], "flange." + side)) return e;
    if (auto e = check_transform(params.X_FT[a], "tool." + side)) return e;
    if (auto e = check_transform(params.X_FC[a], "camera." + side)) return e;
    const CameraIntrinsics& K = params.camera_intrinsics[a];
    const std::string c = "camera_intrinsics." + side;
    if (K.width_px < 16 || K.height_px < 16 || K.width_px > 8192 || K.height_px > 8192)
      return ConfigError{c + ".image_px", "width and height must be 16..8192 px"};
    if (!std::isfinite(K.fx_px) || !std::isfinite(K.fy_px) || !(K.fx_px > 0.0) || !(K.fy_px > 0.0))
      return ConfigError{c + ".focal_px", "focal lengths must be positive and finite [px]"};
    if (!std::isfinite(K.cx_px) || !std::isfinite(K.cy_px) || K.cx_px < -0.5 || K.cy_px < -0.5 ||
        K.cx_px > K.width_px - 0.5 || K.cy_px > K.height_px - 0.5)
      return ConfigError{c + ".principal_px", "the principal point must lie inside the image [px]"};
    for (double d : K.distortion)
      if (!std::isfinite(d)) return ConfigError{c + ".distortion", "coefficients must be finite"};
  }
  return std::nullopt;
}

RobotModelParams sda10_params() {
  RobotModelParams P;
  P.name = "motoman_sda10";
  // Shoulder, elbow and wrist centres of the left arm at q = 0 (arm straight out along +y).
  const double x = 0.1, z = 1.2, y_shoulder = 0.265, upper = 0.36, fore = 0.36, wrist_flange = 0.155;
  const double y_elbow = y_shoulder + upper, y_wrist = y_elbow + fore, y_flange = y_wrist + wrist_flange;
  const Vector3d ex = Vector3d::UnitX(), ey = Vector3d::UnitY(), ez = Vector3d::UnitZ();

  struct Axis {
    const char* name;
    Vector3d h;
    double y;
    double limit_deg;
    double vel_deg_s;
  };
  // Left arm axes at q = 0 (Yaskawa convention, motoman_sda10f_support): S +y, L -z, E +y,
  // U +z, R -y, B +z, T +y.
  const std::array<Axis, kArmJoints> left{{
      {"s", ey, y_shoulder, 180.0, 170.0},
      {"l", -ez, y_shoulder, 110.0, 170.0},
      {"e", ey, y_shoulder, 170.0, 170.0},
      {"u", ez, y_elbow, 135.0, 170.0},
      {"r", -ey, y_elbow, 180.0, 200.0},
      {"b", ez, y_wrist, 110.0, 200.0},
      {"t", ey, y_wrist, 180.0, 400.0},
  }};

  auto& torso = P.joints[0];
  torso.name = "torso";
  torso.h_B = ez;
  torso.p_B = Vector3d::Zero();
  torso.lower_rad = -deg(170.0);
  torso.upper_rad = deg(170.0);
  torso.velocity_max_rad_s = deg(130.0);

  // The right arm is the mirror image through the x-z plane: points (x, -y, z); an axis is an
  // axial vector, so it maps as h_R = -M h_L with M = diag(1, -1, 1). With this convention
  // q_right = q_left (and torso -> -torso) gives the mirrored pose.
  const Eigen::DiagonalMatrix<double, 3> M(1.0, -1.0, 1.0);
  for (int j = 0; j < kArmJoints; ++j) {
    const Axis& a = left[static_cast<std::size_t>(j)];
    auto& L = P.joints[static_cast<std::size_t>(joint_index(Arm::kLeft, j + 1))];
    auto& R = P.joints[static_cast<std::size_t>(joint_index(Arm::kRight, j + 1))];
    L.name = std::string("left_") + a.name;
    R.name = std::string("right_") + a.name;
    L.h_B = a.h;
    R.h_B = -(M * a.h);
    L.p_B = Vector3d(x, a.y, z);
    R.p_B = Vector3d(x, -a.y, z);
    L.lower_rad = R.lower_rad = -deg(a.limit_deg);
    L.upper_rad = R.upper_rad = deg(a.limit_deg);
    L.velocity_max_rad_s = R.velocity_max_rad_s = deg(a.vel_deg_s);
  }

  // Flange frames at q = 0: z out of the flange along the arm, x forward.
  P.X_BF0[0].R = Eigen::AngleAxisd(-std::numbers::pi / 2, ex).toRotationMatrix();  // z_F = +y
  P.X_BF0[0].p = Vector3d(x, y_flange, z);
  P.X_BF0[1].R = Eigen::AngleAxisd(std::numbers::pi / 2, ex).toRotationMatrix();  // z_F = -y
  P.X_BF0[1].p = Vector3d(x, -y_flange, z);

  // Tool: ATI Mini45 (15.7 mm) on an adapter plate, plus the rubber contact pad: the pad's centre
  // 75 mm out along the flange z axis.
  for (auto& X : P.X_FT) X = Transform{Matrix3d::Identity(), Vector3d(0.0, 0.0, 0.075)};
  // Camera on the side of the wrist, 70 mm off the flange axis along x_F, looking along z_F and
  // tilted 10 degrees toward the axis so that the pad and what lies in front of it are in view.
  for (auto& X : P.X_FC) X = Transform{Eigen::AngleAxisd(-deg(10.0), ey).toRotationMatrix(), Vector3d(0.07, 0.0, 0.0)};

  // Home: elbows bent 88 degrees and below the shoulders, pads facing each other across the body's
  // mid-plane (pad normals -y / +y within 1e-3), 0.40 m apart, 0.55 m in front of the torso axis,
  // 1.0 m high; found by damped least squares for that pad pose, maximising the smallest singular
  // value of the Jacobian (0.195 here, against 0.07 for a straight-elbow pose).
  P.q_home.setZero();
  const std::array<double, kArmJoints> home_deg{24.3, 27.6, -0.5, -87.7, -0.3, -64.7, 113.8};
  for (Arm arm : kArms)
    for (int j = 0; j < kArmJoints; ++j) P.q_home[joint_index(arm, j + 1)] = deg(home_deg[static_cast<std::size_t>(j)]);
  return P;
}

DualArmModel::DualArmModel(const RobotModelParams& params) : params_(params), name_(params.name) {
  if (auto e = validate(params)) throw std::invalid_argument(e->field + ": " + e->message);
  for (int i = 0; i < kNumJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    h_B_[k] = params.joints[k].h_B.normalized();
    p_B_[k] = params.joints[k].p_B;
    joint_names_[k] = params.joints[k].name;
    lower_rad_[i] = params.joints[k].lower_rad;
    upper_rad_[i] = params.joints[k].upper_rad;
    velocity_max_rad_s_[i] = params.joints[k].velocity_max_rad_s;
  }
  X_BF0_ = params.X_BF0;
  X_FT_ = params.X_FT;
  X_FC_ = params.X_FC;
  q_home_ = params.q_home;
}

}  // namespace dualarm::control
