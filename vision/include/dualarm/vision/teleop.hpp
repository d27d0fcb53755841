#pragma once
/// @file Teleoperation: the operator's hands pose (vision/gestures.hpp) -> the held object's
/// desired pose in the robot base B (paper Sec. V.D: "the desired trajectory for the object using
/// their relative hand positions, coordinated in real time with the current pose of the object").
///
/// Clutched: at clutch() (teleoperation starts or resumes) the object's pose X_BO0 and the hands
/// pose H0 are stored; afterwards the goal is the object moved by the hands' change since then,
/// expressed in B through the tracker's orientation R_BK:
///   R_goal = (R_BK R_KH R_KH0^T R_BK^T) R_BO0,   p_goal = p_BO0 + scale R_BK (p_KH - p_KH0),
/// with the rotation from the clutch limited to max_rotation_rad and the position clamped to the
/// workspace box. The command moves towards the goal at most max_speed_m_s and max_rate_rad_s
/// (a rate limit on the cycle, so a jump in the tracker never reaches the robot).
/// Posture gate: while the hands' distance differs from the clutch's by more than width_gate_m
/// (the operator is making a gesture: hands together or far apart), the goal holds where it was,
/// so a gesture never drags the object.
/// Real-time safe: runs on the cycle (header-only, fixed-size Eigen, noexcept).

#include <dualarm/control/types.hpp>
#include <dualarm/vision/gestures.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace dualarm::vision {

struct TeleopParams {
  /// The tracker's orientation in B. Default: the tracker at the robot looking forward along x_B
  /// at the operator (z_K = x_B), y_K up (= z_B), x_K = y_K x z_K = y_B.
  control::Matrix3d R_BK = (control::Matrix3d() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished();
  double scale = 1.0;             ///< object translation per hand translation [-]
  double max_speed_m_s = 0.10;    ///< command rate limit, translation [m/s]
  double max_rate_rad_s = 0.5;    ///< command rate limit, rotation [rad/s]
  double max_rotation_rad = 0.7;  ///< largest rotation from the clutch orientation [rad]
  /// Box the object's position stays in, relative to its position at the clutch [m].
  control::Vector3d box_min_m{-0.15, -0.15, -0.10};
  control::Vector3d box_max_m{0.15, 0.15, 0.15};
  double width_gate_m = 0.2;  ///< posture gate on the hand-to-hand distance [m]
};

class TeleopMapper {
 public:
  explicit TeleopMapper(const TeleopParams& p = {}) noexcept : p_(p) {}

  /// Teleoperation starts (or resumes) with the object at X_BO_now and the hands at `hands`.
  /// Without valid hands the mapper holds X_BO_now until hands arrive (then clutches on them).
  void clutch(const control::Transform& X_BO_now, const HandsPose& hands) noexcept {
    X_BO0_ = X_BO_now;
    X_cmd_ = X_BO_now;
    H0_ = hands;
    clutched_ = hands.valid;
    engaged_ = true;
    last_goal_ = X_BO_now;
  }
  /// Leaves teleoperation: the command holds at `X_hold`.
  void release(const control::Transform& X_hold) noexcept {
    engaged_ = false;
    clutched_ = false;
    X_cmd_ = X_hold;
    last_goal_ = X_hold;
  }
  bool engaged() const noexcept { return engaged_; }

  /// Whether a hands pose moves the object: valid, clutched, and within the posture gate.
  bool follows(const HandsPose& h) const noexcept {
    return clutched_ && h.valid && std::abs(h.width_m - H0_.width_m) <= p_.width_gate_m;
  }

  /// The goal for a hands pose (no rate limit); the last goal when the pose does not follow.
  control::Transform goal(const HandsPose& h) const noexcept {
    if (!follows(h)) return last_goal_;
    const control::Matrix3d dR_K = h.R_KH * H0_.R_KH.transpose();
    Eigen::AngleAxisd aa(control::Matrix3d(p_.R_BK * dR_K * p_.R_BK.transpose()));
    if (aa.angle() > p_.max_rotation_rad) aa.angle() = p_.max_rotation_rad;
    control::Transform X;
    X.R = aa.toRotationMatrix() * X_BO0_.R;
    const control::Vector3d d_B = p_.scale * (p_.R_BK * (h.p_KH_K - H0_.p_KH_K));
    X.p = X_BO0_.p + d_B.cwiseMax(p_.box_min_m).cwiseMin(p_.box_max_m);
    return X;
  }

  /// One cycle of dt [s] with the newest hands pose: the rate-limited command.
  const control::Transform& step(const HandsPose& h, double dt) noexcept {
    if (!engaged_) return X_cmd_;
    if (!clutched_ && h.valid) {  // hands arrived after the clutch: clutch on them now
      H0_ = h;
      X_BO0_ = X_cmd_;
      last_goal_ = X_cmd_;
      clutched_ = true;
    }
    const control::Transform G = goal(h);
    last_goal_ = G;
    const control::Vector3d dp = G.p - X_cmd_.p;
    const double step_p = p_.max_speed_m_s * dt;
    X_cmd_.p += dp.norm() > step_p ? control::Vector3d(dp * (step_p / dp.norm())) : dp;
    Eigen::AngleAxisd aa(control::Matrix3d(G.R * X_cmd_.R.transpose()));
    const double step_r = p_.max_rate_rad_s * dt;
    if (aa.angle() > step_r) aa.angle() = step_r;
    X_cmd_.R = aa.toRotationMatrix() * X_cmd_.R;
    // Keep R orthonormal over long runs.
    const Eigen::Quaterniond q(X_cmd_.R);
    X_cmd_.R = q.normalized().toRotationMatrix();
    return X_cmd_;
  }

  const control::Transform& command() const noexcept { return X_cmd_; }
  const TeleopParams& params() const noexcept { return p_; }

 private:
  TeleopParams p_;
  control::Transform X_BO0_{};
  control::Transform X_cmd_{};
  control::Transform last_goal_{};
  HandsPose H0_{};
  bool clutched_ = false;
  bool engaged_ = false;
};

}  // namespace dualarm::vision
