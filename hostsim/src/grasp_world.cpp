#include <dualarm/hostsim/grasp_world.hpp>

#include <cmath>
#include <stdexcept>

namespace dualarm::hostsim {
namespace {

using control::Arm;
using control::kArms;
using control::Transform;
using control::Vector3d;
using control::Vector6d;

FtSensorParams sensor_params(const control::DualArmModel& model, const GraspWorldParams& p, Arm arm,
                             Transform& X_FS_out) {
  FtSensorParams s = p.sensors[static_cast<std::size_t>(control::arm_index(arm))];
  X_FS_out = Transform{control::Matrix3d::Identity(), Vector3d(0.0, 0.0, p.sensor_offset_m)};
  s.X_FS = X_FS_out;
  s.X_ST = X_FS_out.inverse() * model.X_FT(arm);
  s.seed += static_cast<std::uint64_t>(control::arm_index(arm)) * 0x9e3779b97f4a7c15ull;  // independent noise
  s.gravity_B = p.physics.gravity_B;
  return s;
}

// Rotation vector of R (log map), for pad angular velocities by finite difference.
Vector3d rotation_vector(const control::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace

GraspWorld::GraspWorld(const control::DualArmModel& model, const config::ObjectParams& object,
                       const GraspWorldParams& params, const control::Vector15d& q0_rad,
                       const control::Transform& X_BO0)
    : model_(model),
      robot_(model, params.plant, q0_rad),
      physics_(std::make_unique<RigidObjectPhysics>(object, params.physics)),
      sensors_{FtSensorModel(sensor_params(model, params, Arm::kLeft, X_FS_[0])),
               FtSensorModel(sensor_params(model, params, Arm::kRight, X_FS_[1]))},
      period_s_(params.plant.period_s) {
  // X_FS_ is declared after sensors_, so its default initialiser ran after sensor_params() wrote
  // it above: take the values from the sensors' own parameters (found by clang's
  // -Wuninitialized under the fuzz build; GraspWorld::X_FS() used to return the identity).
  for (Arm arm : kArms) X_FS_[idx(arm)] = sensors_[idx(arm)].params().X_FS;
  physics_->reset(X_BO0);
  control::forward_kinematics(model_, robot_.q_true(), kin_);
  X_BT_ = kin_.X_BT;
  last_sequence_.fill(0xffffffffu);
  sense();
}

control::ToolLoad GraspWorld::tool_load(Arm arm) const noexcept {
  const FtSensorParams& p = sensors_[idx(arm)].params();
  return control::ToolLoad{p.tool_mass_kg, p.p_SCm_S};
}

control::LinkStatus GraspWorld::read(control::JointMeasurement& out) noexcept {
  if (silent_) return control::LinkStatus::kNoData;
  return robot_.read(out);
}

control::LinkStatus GraspWorld::write(const control::Vector15d& dq_rad) noexcept {
  const control::LinkStatus st = robot_.write(silent_ ? control::Vector15d(control::Vector15d::Zero()) : dq_rad);
  const std::array<Transform, control::kNumArms> X_prev = X_BT_;
  control::forward_kinematics(model_, robot_.q_true(), kin_);
  X_BT_ = kin_.X_BT;
  std::array<Vector6d, control::kNumArms> V_BT;
  for (Arm arm : kArms) {
    const auto a = idx(arm);
    V_BT[a].head<3>() = rotation_vector(X_BT_[a].R * X_prev[a].R.transpose()) / period_s_;
    V_BT[a].tail<3>() = (X_BT_[a].p - X_prev[a].p) / period_s_;
  }
  physics_->step(X_BT_, V_BT, period_s_);
  sense();
  return st;
}

void GraspWorld::sense() noexcept {
  const auto t_ns = static_cast<std::int64_t>(std::llround(robot_.time_s() * 1e9));
  for (Arm arm : kArms) {
    const auto a = idx(arm);
    const Transform X_BS = kin_.X_BF[a] * X_FS_[a];
    sensors_[a].update(physics_->wrench_on_pad_B(arm), X_BS, t_ns);
  }
}

control::LinkStatus GraspWorld::read(Arm arm, control::FtMeasurement& out) noexcept {
  const auto a = idx(arm);
  const FtSample& s = sensors_[a].latest();
  out.wrench_S = s.wrench_S;
  out.t_ns = s.t_ns;
  out.sequence = s.sequence;
  out.saturated = s.saturated;
  if (s.sequence == last_sequence_[a]) return control::LinkStatus::kNoData;
  last_sequence_[a] = s.sequence;
  return control::LinkStatus::kOk;
}

}  // namespace dualarm::hostsim
