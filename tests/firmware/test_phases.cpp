// The phases of the cycle (firmware/grasp_cycle.hpp, locate_cycle.hpp, mission.hpp) against link
// doubles, tens to a few thousand cycles each, no simulator: an ideal robot that executes each
// increment at once, F/T sensors that report what the test scripts, vision results made from the
// true object pose. What each test checks is a property of the phase: the approach moves along
// the pad normals and stops at contact or at its travel limit, non-finite input never reaches the
// robot, the locate estimate is the truth when vision is perfect, the mission reports a fault's
// real cause and hands the robot from locate to the grasp without a jump.
#include <dualarm/config/object.hpp>
#include <dualarm/config/tag_layout.hpp>
#include <dualarm/control/camera.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/firmware/cycle_core.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>
#include <dualarm/firmware/locate_cycle.hpp>
#include <dualarm/firmware/mission.hpp>
#include <dualarm/firmware/mission_factory.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace dualarm::firmware {
namespace {

using control::Arm;
using control::kArms;
using control::LinkStatus;
using control::Transform;
using control::Vector15d;
using control::Vector3d;

constexpr std::int64_t kPeriodNs = 2'000'000;
constexpr double kDt = 0.002;

const control::DualArmModel& phases_sda10() {
  static const control::DualArmModel model(control::sda10_params());
  return model;
}

// The robot without dead time: each write moves q by dq at once, and the next read returns it.
class IdealRobot final : public control::RobotLink {
 public:
  explicit IdealRobot(const Vector15d& q0) : q_(q0) {}
  LinkStatus read(control::JointMeasurement& out) noexcept override {
    if (silent) return LinkStatus::kNoData;
    out.q_rad = q_;
    if (nan_angles) out.q_rad[4] = std::numeric_limits<double>::quiet_NaN();
    out.t_ns = t_ns_;
    out.sequence = sequence_;
    return LinkStatus::kOk;
  }
  LinkStatus write(const Vector15d& dq) noexcept override {
    if (!dq.allFinite()) ++nonfinite_writes;
    last_dq = dq;
    q_ += dq;
    t_ns_ += kPeriodNs;
    ++sequence_;
    ++writes;
    return LinkStatus::kOk;
  }
  std::int64_t t_ns() const noexcept { return t_ns_; }
  const Vector15d& q() const noexcept { return q_; }

  bool silent = false;
  bool nan_angles = false;
  std::uint64_t writes = 0, nonfinite_writes = 0;
  Vector15d last_dq = Vector15d::Zero();

 private:
  Vector15d q_;
  std::int64_t t_ns_ = 0;
  std::uint32_t sequence_ = 1;
};

// Two F/T sensors mounted at the flanges (S = F, no tool) that report, for each arm, the force
// F_B the test sets as the object's push on the pad: the sample is what pad_force_on_object_B()
// turns back into F_B at the robot's current flange orientation.
class ScriptedFt final : public control::FtSource {
 public:
  ScriptedFt(const IdealRobot& robot, const control::DualArmModel& model) : robot_(robot), model_(model) {}
  LinkStatus read(Arm arm, control::FtMeasurement& out) noexcept override {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    control::forward_kinematics(model_, robot_.q(), kin_);
    out.wrench_S.setZero();
    out.wrench_S.tail<3>() = -(kin_.X_BF[a].R.transpose() * F_B[a]);
    if (nan) out.wrench_S[5] = std::numeric_limits<double>::quiet_NaN();
    out.t_ns = robot_.t_ns();
    ++out.sequence;
    return LinkStatus::kOk;
  }
  std::array<Vector3d, control::kNumArms> F_B{Vector3d::Zero(), Vector3d::Zero()};
  bool nan = false;

 private:
  const IdealRobot& robot_;
  const control::DualArmModel& model_;
  control::KinematicsData kin_{};
};

CycleClock clock_at(std::uint64_t n) {
  CycleClock c;
  c.n = n;
  c.t_ns = static_cast<std::int64_t>(n) * kPeriodNs;
  c.t_s = static_cast<double>(n) * kDt;
  c.period_us = kDt * 1e6;
  return c;
}

GraspCycleOptions grasp_options() {
  GraspCycleOptions o;
  o.cycle.control.period_s = kDt;
  o.monitor.period_s = kDt;
  return o;  // X_FS identity, no tool: what ScriptedFt assumes
}

// --- GraspCycle ---------------------------------------------------------------------------------

struct GraspBench {
  GraspBench()
      : robot(phases_sda10().q_home()),
        ft(robot, phases_sda10()),
        core(phases_sda10(), robot, 20, nullptr),
        cycle(core, ft, grasp_options()) {
    EXPECT_TRUE(core.initialize());
    cycle.start();
  }
  GraspCycleResult step() { return cycle.step(clock_at(n++), false); }
  IdealRobot robot;
  ScriptedFt ft;
  CycleCore core;
  GraspCycle cycle;
  std::uint64_t n = 0;
};

TEST(GraspPhase, HoldKeepsTheToolsWhereTheyAre) {
  GraspBench b;
  const Transform X0 = b.core.kinematics().X_BT[0];
  for (int k = 0; k < 50; ++k) {
    const GraspCycleResult r = b.step();
    ASSERT_EQ(r.phase, GraspPhase::kHold);
    ASSERT_EQ(r.base.fault, CycleFault::kNone);
  }
  EXPECT_LT((b.core.kinematics().X_BT[0].p - X0.p).norm(), 1e-9);
  EXPECT_EQ(b.robot.writes, 50u);
}

TEST(GraspPhase, ApproachMovesAlongThePadNormalsUntilBothTouchThenGrasps) {
  GraspBench b;
  const std::array<Vector3d, 2> p0{b.core.kinematics().X_BT[0].p, b.core.kinematics().X_BT[1].p};
  const std::array<Vector3d, 2> n{b.core.kinematics().X_BT[0].R.col(2), b.core.kinematics().X_BT[1].R.col(2)};
  b.cycle.start_approach(Transform{});
  const double speed = grasp_options().approach_speed_m_s;
  // 100 cycles free: each pad advances along its own normal at the approach speed.
  for (int k = 0; k < 100; ++k) ASSERT_EQ(b.step().phase, GraspPhase::kApproach);
  for (std::size_t a = 0; a < 2; ++a) {
    const Vector3d d = b.core.kinematics().X_BT[a].p - p0[a];
    EXPECT_GT(d.dot(n[a]) / d.norm(), 0.999) << a;  // along the normal
    EXPECT_NEAR(d.dot(n[a]), speed * 100 * kDt, 0.2 * speed * 100 * kDt) << a;
  }
  // The left pad touches: it stops; the right one goes on.
  b.ft.F_B[0] = 5.0 * n[0];
  GraspCycleResult r = b.step();
  ASSERT_TRUE(r.in_contact[0]);
  ASSERT_FALSE(r.in_contact[1]);
  const Vector3d left_at_contact = b.core.kinematics().X_BT[0].p;
  for (int k = 0; k < 50; ++k) ASSERT_EQ(b.step().phase, GraspPhase::kApproach);
  EXPECT_LT((b.core.kinematics().X_BT[0].p - left_at_contact).norm(), 1e-4);
  // The right pad touches too: the grasp begins in that cycle.
  b.ft.F_B[1] = 5.0 * n[1];
  r = b.step();
  EXPECT_EQ(r.phase, GraspPhase::kGrasp);
  EXPECT_EQ(b.robot.nonfinite_writes, 0u);
}

TEST(GraspPhase, ApproachWithoutContactStopsAtItsTravelLimit) {
  GraspBench b;
  GraspCycleOptions o = grasp_options();
  o.approach_travel_max_m = 0.002;  // 2 mm: 0.5 s at 4 mm/s
  GraspCycle cycle(b.core, b.ft, o);
  cycle.start();
  const Vector3d p0 = b.core.kinematics().X_BT[0].p;
  cycle.start_approach(Transform{});
  int exhausted_at = -1;
  for (int k = 0; k < 600 && exhausted_at < 0; ++k) {
    if (cycle.step(clock_at(b.n++), false).approach_exhausted) exhausted_at = k;
  }
  ASSERT_GT(exhausted_at, 0) << "the approach never gave up";
  EXPECT_NEAR(exhausted_at * kDt, 0.5, 0.1);
  const Vector3d p_stop = b.core.kinematics().X_BT[0].p;
  for (int k = 0; k < 100; ++k) (void)cycle.step(clock_at(b.n++), false);
  EXPECT_LT((b.core.kinematics().X_BT[0].p - p_stop).norm(), 2e-4) << "the pad closed on air";
  EXPECT_LT((p_stop - p0).norm(), 0.0025);
}

TEST(GraspPhase, NonFiniteForcesAreAFaultAndNeverReachTheRobot) {
  GraspBench b;
  b.cycle.start_approach(Transform{});
  for (int k = 0; k < 20; ++k) (void)b.step();
  b.ft.nan = true;
  bool invalid = false;
  for (int k = 0; k < 20; ++k) {
    (void)b.step();
    invalid = invalid || b.cycle.grasp_faults().active[static_cast<std::size_t>(control::GraspFault::kInvalidInput)];
  }
  EXPECT_TRUE(invalid);
  EXPECT_EQ(b.robot.nonfinite_writes, 0u);
}

TEST(GraspPhase, ASilentRobotLatchesStaleAndEveryLaterWriteIsAHold) {
  GraspBench b;
  for (int k = 0; k < 10; ++k) (void)b.step();
  b.robot.silent = true;
  int stale_at = -1;
  for (int k = 0; k < 40; ++k) {
    const GraspCycleResult r = b.step();
    if (r.base.fault == CycleFault::kLinkStale && stale_at < 0) stale_at = k;
    if (stale_at >= 0) {
      ASSERT_TRUE(b.robot.last_dq.isZero(0.0)) << k;
    }
  }
  EXPECT_EQ(stale_at, 20);  // stale_cycles_max = 20 periods of kNoData are tolerated, the 21st is a fault
}

// --- LocateCycle --------------------------------------------------------------------------------

// The object 3 cm forward, 1 cm to the side, 2 cm lower than the default placement (where the
// home pads already face it at the stand-off) and turned 0.1 rad: the servo has work to do.
Transform shifted_placement(const config::ObjectParams& object) {
  Transform X = default_placement(phases_sda10(), object);
  X.R = Eigen::AngleAxisd(0.1, Vector3d::UnitZ()).toRotationMatrix() * X.R;
  X.p += Vector3d(0.03, 0.01, -0.02);
  return X;
}

// What a perfect pipeline delivers for camera `arm` at the current configuration: every plane at
// its true pose, all voters.
vision::VisionResult perfect_result(const control::KinematicsData& kin, Arm arm, const Transform& X_BO,
                                    const control::TagLayout& layout, std::int64_t t_ns, std::uint32_t seq) {
  vision::VisionResult r;
  r.arm = arm;
  r.t_capture_ns = t_ns;
  r.sequence = seq;
  r.num_planes = std::min(layout.planes.size(), vision::kMaxPlanes);
  const auto a = static_cast<std::size_t>(control::arm_index(arm));
  for (std::size_t i = 0; i < r.num_planes; ++i) {
    vision::PlaneResult& p = r.planes[i];
    p.valid = layout.planes[i].contact == static_cast<int>(a);
    p.X_CP = kin.X_BC[a].inverse() * X_BO * layout.planes[i].X_OP;
    p.num_accepted = p.num_votes = 5;
    p.confidence = 1.0;
  }
  return r;
}

struct LocateBench {
  LocateBench()
      : object(config::built_in_object("cardboard_box")),
        layout(config::built_in_tag_layout("cardboard_box")),
        X_BO(shifted_placement(object)),
        robot(phases_sda10().q_home()),
        core(phases_sda10(), robot, 20, nullptr),
        cycle(core, layout, servo_object(phases_sda10(), object, layout), control::VisualServoParams{},
              control_params(), {control::default_wrist_camera(), control::default_wrist_camera()}) {
    EXPECT_TRUE(core.initialize());
    cycle.start();
  }
  static control::TaskControlParams control_params() {
    control::TaskControlParams p;
    p.period_s = kDt;
    return p;
  }
  LocateCycleResult step(bool with_vision) {
    const CycleClock c = clock_at(n++);
    if (with_vision && c.n % 17 == 0) {
      for (Arm arm : kArms) {
        const auto a = static_cast<std::size_t>(control::arm_index(arm));
        (void)queues[a].try_push(perfect_result(core.kinematics(), arm, X_BO, layout, c.t_ns - kPeriodNs, seq++));
      }
    }
    return cycle.step(c, queues[0], queues[1], false);
  }
  config::ObjectParams object;
  control::TagLayout layout;
  Transform X_BO;
  IdealRobot robot;
  CycleCore core;
  LocateCycle cycle;
  std::array<vision::ResultQueue, 2> queues;
  std::uint64_t n = 0;
  std::uint32_t seq = 0;
};

TEST(LocatePhase, HoldsUntilTheObjectIsSeenOrTheSearchBegins) {
  LocateBench b;
  // The search starts after 0.8 s: until then nothing moves.
  for (int k = 0; k < 300; ++k) {
    const LocateCycleResult r = b.step(false);
    ASSERT_FALSE(r.searching) << k;
    ASSERT_TRUE(b.robot.last_dq.isZero(0.0)) << k;
  }
  bool searched = false;
  for (int k = 0; k < 200; ++k) searched = b.step(false).searching || searched;
  EXPECT_TRUE(searched);
  EXPECT_FALSE(b.robot.last_dq.isZero(0.0));
}

TEST(LocatePhase, PerfectVisionPlacesTheObjectAndTheServoClosesOnThePreGraspPoses) {
  LocateBench b;
  const control::TaskTarget goal = control::desired_tool_poses(b.X_BO, servo_object(phases_sda10(), b.object, b.layout),
                                                               control::VisualServoParams{}.standoff_m);
  const auto error = [&] {
    return std::max((b.core.kinematics().X_BT[0].p - goal.X_BT[0].p).norm(),
                    (b.core.kinematics().X_BT[1].p - goal.X_BT[1].p).norm());
  };
  (void)b.step(true);
  const double e0 = error();
  std::printf("[ info     ] locate: initial error %.1f mm\n", e0 * 1e3);
  for (int k = 0; k < 40; ++k) (void)b.step(true);
  ASSERT_TRUE(b.cycle.filter().valid());
  EXPECT_LT((b.cycle.filter().estimate().p - b.X_BO.p).norm(), 1e-6);
  for (int k = 0; k < 400; ++k) ASSERT_EQ(b.step(true).fault, CycleFault::kNone);
  EXPECT_LT(error(), 0.5 * e0) << "from " << e0;
}

TEST(LocatePhase, NonFiniteJointAnglesAreReportedAsSuchAndTheRobotHolds) {
  LocateBench b;
  for (int k = 0; k < 10; ++k) (void)b.step(true);
  b.robot.nan_angles = true;
  const LocateCycleResult r = b.step(true);
  EXPECT_EQ(r.fault, CycleFault::kNonFiniteMeasurement);
  for (int k = 0; k < 20; ++k) {
    (void)b.step(true);
    ASSERT_TRUE(b.robot.last_dq.isZero(0.0));
  }
  EXPECT_EQ(b.robot.nonfinite_writes, 0u);
}

// --- MissionCycle (built by the factory) --------------------------------------------------------

struct MissionBench {
  MissionBench()
      : object(config::built_in_object("cardboard_box")),
        layout(config::built_in_tag_layout("cardboard_box")),
        X_BO(shifted_placement(object)),
        robot(phases_sda10().q_home()),
        ft(robot, phases_sda10()) {
    MissionDevices d;
    d.robot = &robot;
    d.ft = &ft;
    d.cameras = {control::default_wrist_camera(), control::default_wrist_camera()};
    MissionOptions o;
    o.period_s = kDt;
    mission = make_mission(phases_sda10(), object, layout, o, d, nullptr);
    EXPECT_TRUE(mission.cycle->initialize());
  }
  MissionStep step() {
    const CycleClock c = clock_at(n++);
    const MissionCycle& m = *mission.cycle;
    if (m.supervisor().state() == control::MissionState::kLocate && c.n % 17 == 0) {
      for (Arm arm : kArms) {
        const auto a = static_cast<std::size_t>(control::arm_index(arm));
        (void)vision[a].try_push(perfect_result(m.core().kinematics(), arm, X_BO, layout, c.t_ns - kPeriodNs, seq++));
      }
    }
    return mission.cycle->step(c, vision[0], vision[1], operator_commands, false);
  }
  config::ObjectParams object;
  control::TagLayout layout;
  Transform X_BO;
  IdealRobot robot;
  ScriptedFt ft;
  Mission mission;
  std::array<vision::ResultQueue, 2> vision;
  vision::OperatorQueue operator_commands;
  std::uint64_t n = 0;
  std::uint32_t seq = 0;
};

TEST(MissionPhase, NonFiniteJointAnglesStopTheMissionWithTheirOwnCause) {
  MissionBench b;
  for (int k = 0; k < 20; ++k) (void)b.step();
  b.robot.nan_angles = true;
  MissionStep s;
  for (int k = 0; k < 5 && !s.sup.changed; ++k) s = b.step();
  ASSERT_TRUE(s.sup.changed);
  EXPECT_EQ(s.sup.state, control::MissionState::kStopped);
  EXPECT_EQ(s.sup.cause, control::BreakCause::kRobotMeasurementInvalid);  // not robot_link_lost
  EXPECT_EQ(b.robot.nonfinite_writes, 0u);
}

TEST(MissionPhase, ASilentRobotStopsTheMissionAsALostLink) {
  MissionBench b;
  for (int k = 0; k < 20; ++k) (void)b.step();
  b.robot.silent = true;
  int stopped_at = -1;
  for (int k = 0; k < 40 && stopped_at < 0; ++k) {
    if (b.step().sup.changed) stopped_at = k;
  }
  ASSERT_GE(stopped_at, 0);
  EXPECT_EQ(stopped_at, 20);  // the 21st period without a state
  EXPECT_EQ(b.mission.cycle->supervisor().state(), control::MissionState::kStopped);
  EXPECT_EQ(b.mission.cycle->supervisor().cause(), control::BreakCause::kRobotLinkLost);
}

TEST(MissionPhase, LocateHandsTheRobotToTheGraspWithoutAJump) {
  MissionBench b;
  const double dq_max = control::TaskControlParams{}.joint_velocity_limit_rad_s * kDt * (1.0 + 1e-9);
  Vector15d q_before = b.mission.cycle->core().q_cmd();
  int handed_over_at = -1;
  for (int k = 0; k < 5000 && handed_over_at < 0; ++k) {
    const MissionStep s = b.step();
    ASSERT_LE(b.robot.last_dq.cwiseAbs().maxCoeff(), dq_max) << k;
    if (s.sup.changed && s.sup.state == control::MissionState::kApproach) handed_over_at = k;
  }
  ASSERT_GE(handed_over_at, 0) << "never aligned: state " << control::to_string(b.mission.cycle->supervisor().state());
  // The hand-over moved nothing: the grasp holds where the locate cycle commanded.
  q_before = b.mission.cycle->core().q_cmd();
  const Transform X_cmd_L = b.mission.cycle->core().commanded_kinematics().X_BT[0];
  for (int k = 0; k < 30; ++k) {
    const MissionStep s = b.step();
    ASSERT_TRUE(s.grasp_cycle);
    ASSERT_LE(b.robot.last_dq.cwiseAbs().maxCoeff(), dq_max) << k;
  }
  EXPECT_EQ(b.mission.cycle->grasp().phase(), GraspPhase::kApproach);
  // 30 cycles of approach at 6 mm/s: the left pad moved about 0.36 mm, along its normal only.
  const Vector3d d = b.mission.cycle->core().commanded_kinematics().X_BT[0].p - X_cmd_L.p;
  EXPECT_GT(d.dot(X_cmd_L.R.col(2)), 0.0);
  EXPECT_LT(d.norm(), 0.002);
  EXPECT_LT((b.mission.cycle->core().q_cmd() - q_before).cwiseAbs().maxCoeff(), 30 * dq_max);
}

// The real cell's data sheet may have no contact stiffness and no friction: the factory still builds
// the mission, with the configured squeeze gain (no stiffness to cap it by) and the crush limit from
// the weight.
TEST(MissionFactory, BuildsFromADataSheetWithoutStiffnessOrFriction) {
  config::ObjectParams sheet = config::built_in_object("cooler");
  sheet.stiffness.reset();
  sheet.friction_mu.reset();
  IdealRobot robot(phases_sda10().q_home());
  ScriptedFt ft(robot, phases_sda10());
  MissionDevices d;
  d.robot = &robot;
  d.ft = &ft;
  MissionOptions o;
  o.period_s = kDt;
  o.grasp.squeeze.setpoint_n = 20.0;
  o.grasp.squeeze.gain_m_s_n = 8e-4;  // `dualarm sim`'s K_f, above the cooler's cap
  const Mission m = make_mission(phases_sda10(), sheet, config::built_in_tag_layout("cooler"), o, d, nullptr);
  EXPECT_EQ(m.grasp.squeeze.gain_m_s_n, 8e-4);
  const Mission capped = make_mission(phases_sda10(), config::built_in_object("cooler"),
                                      config::built_in_tag_layout("cooler"), o, d, nullptr);
  EXPECT_LT(capped.grasp.squeeze.gain_m_s_n, m.grasp.squeeze.gain_m_s_n);  // the cooler's curve caps it
  EXPECT_EQ(m.grasp.monitor.crush_limit_n, capped.grasp.monitor.crush_limit_n);
  ASSERT_NE(m.cycle, nullptr);
  EXPECT_TRUE(m.cycle->initialize());
}

}  // namespace
}  // namespace dualarm::firmware
