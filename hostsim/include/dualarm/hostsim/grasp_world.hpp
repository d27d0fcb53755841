#pragma once
/// @file The simulated world of a grasp: the robot plant, the object and its contacts, and the two
/// wrist F/T sensors, advanced together one HSC tick per write(). It is both the RobotLink and the
/// FtSource the executive talks to, so the executive cannot tell it from the real robot.
///
/// One write(dq) = one tick of dt:
///  1. the plant takes the increments and advances (SimulatedRobot);
///  2. forward kinematics at the plant's true joint angles gives the pad poses X_BT; their
///     velocities are the finite difference over the tick;
///  3. the object physics advances by dt with the pads moving kinematically;
///  4. each F/T sensor sees the object's wrench on its pad plus the tool's weight, at its pose X_BS.

#include <dualarm/config/object.hpp>
#include <dualarm/control/ft_source.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/hostsim/ft_sensor.hpp>
#include <dualarm/hostsim/grasp_physics.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <array>
#include <memory>

namespace dualarm::hostsim {

struct GraspWorldParams {
  PlantParams plant{};
  PhysicsParams physics{};
  std::array<FtSensorParams, control::kNumArms> sensors{};  ///< X_FS and X_ST are set from the model
  double sensor_offset_m = 0.0157;                          ///< Mini45 thickness: sensor origin along the flange z [m]
};

class GraspWorld final : public control::RobotLink, public control::FtSource {
 public:
  /// @param X_BO0 initial object pose (at rest on its table). Throws on invalid parameters.
  GraspWorld(const control::DualArmModel& model, const config::ObjectParams& object, const GraspWorldParams& params,
             const control::Vector15d& q0_rad, const control::Transform& X_BO0);

  [[nodiscard]] control::LinkStatus read(control::JointMeasurement& out) noexcept override;
  [[nodiscard]] control::LinkStatus write(const control::Vector15d& dq_rad) noexcept override;
  [[nodiscard]] control::LinkStatus read(control::Arm arm, control::FtMeasurement& out) noexcept override;

  /// The sensor frame in the flange frame and the tool load below it, as configured.
  const control::Transform& X_FS(control::Arm arm) const noexcept { return X_FS_[idx(arm)]; }
  control::ToolLoad tool_load(control::Arm arm) const noexcept;

  SimulatedRobot& robot() noexcept { return robot_; }
  const SimulatedRobot& robot() const noexcept { return robot_; }
  RigidObjectPhysics& physics() noexcept { return *physics_; }
  const RigidObjectPhysics& physics() const noexcept { return *physics_; }
  FtSensorModel& sensor(control::Arm arm) noexcept { return sensors_[idx(arm)]; }
  /// Pad poses at the plant's true configuration after the last tick.
  const std::array<control::Transform, control::kNumArms>& X_BT_true() const noexcept { return X_BT_; }
  double time_s() const noexcept { return robot_.time_s(); }
  /// Fault injection: the robot stops answering (read() gives kNoData) and holds where it is
  /// (increments are not applied), as a robot whose link went silent; time still advances.
  void set_silent(bool silent) noexcept { silent_ = silent; }

 private:
  static std::size_t idx(control::Arm a) noexcept { return static_cast<std::size_t>(control::arm_index(a)); }
  void sense() noexcept;
  const control::DualArmModel& model_;
  SimulatedRobot robot_;
  std::unique_ptr<RigidObjectPhysics> physics_;
  std::array<FtSensorModel, control::kNumArms> sensors_;
  std::array<control::Transform, control::kNumArms> X_FS_{};
  std::array<std::uint32_t, control::kNumArms> last_sequence_{};
  std::array<control::Transform, control::kNumArms> X_BT_{};
  control::KinematicsData kin_{};
  double period_s_;
  bool silent_ = false;
};

}  // namespace dualarm::hostsim
