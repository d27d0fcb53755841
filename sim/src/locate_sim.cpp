// `dualarm sim --scenario locate`: visual servoing to the pre-grasp alignment (locate_sim.hpp).
#include <dualarm/sim/locate_sim.hpp>

#include <dualarm/firmware/executive.hpp>
#include <dualarm/firmware/mission_factory.hpp>
#include <dualarm/firmware/runner.hpp>
#include <dualarm/sim/delay_line.hpp>
#include <dualarm/sim/wrist_cameras.hpp>

#include <dualarm/hostsim/simulated_robot.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <thread>

namespace dualarm::sim {

using namespace dualarm::firmware;
using control::Arm;
using control::kArms;
using control::Transform;
using control::Vector3d;

namespace {

// The locate scenario's robot has no wrist F/T sensors (nothing reads them before the approach).
class NoForceSensors final : public control::FtSource {
 public:
  control::LinkStatus read(Arm, control::FtMeasurement&) noexcept override { return control::LinkStatus::kNoData; }
};

constexpr auto idx(Arm arm) noexcept { return static_cast<std::size_t>(control::arm_index(arm)); }

// splitmix64: a portable, seeded sequence (std distributions differ between libraries).
struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() noexcept {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) noexcept {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53;
  }
};

}  // namespace

control::Vector15d observation_pose(const control::DualArmModel& model, double back_m) {
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  control::TaskTarget target;
  for (Arm arm : kArms) {
    const std::size_t a = idx(arm);
    target.X_BT[a] = kin.X_BT[a];
    // Back out along the pad's own axis (away from what it faces).
    target.X_BT[a].p -= back_m * kin.X_BT[a].R.col(2);
  }
  control::TaskControlParams p;
  p.joint_velocity_limit_rad_s = 1.0;
  control::TaskSpaceController ctl(model, p);
  control::Vector15d q = model.q_home();
  control::TaskControlOutput out;
  for (int i = 0; i < 20000; ++i) {
    control::forward_kinematics(model, q, kin);
    if (ctl.step(kin, q, kin, target, out) != control::Status::kOk) break;
    q += out.dq_rad;
    if (out.error.norm() < 1e-7) break;
  }
  control::forward_kinematics(model, q, kin);
  for (Arm arm : kArms) {
    const std::size_t a = idx(arm);
    if ((kin.X_BT[a].p - target.X_BT[a].p).norm() > 1e-4)
      throw std::runtime_error("observation pose: the arms cannot back out by " + std::to_string(back_m) + " m");
  }
  return q;
}

Transform random_placement(const control::DualArmModel& model, const config::ObjectParams& object, std::uint64_t seed) {
  SplitMix rng{seed * 0x2545F4914F6CDD1DULL + 17};
  const Transform X0 = default_placement(model, object);
  const Vector3d shift(rng.uniform(-0.06, 0.06), rng.uniform(-0.02, 0.02), rng.uniform(-0.05, 0.05));
  const double yaw = rng.uniform(-15.0, 15.0) * std::numbers::pi / 180.0;
  // Yaw about the contacts' midpoint (the object turns in place on the table).
  const Vector3d c_B = X0 * (0.5 * (object.contacts[0].p_O + object.contacts[1].p_O));
  const control::Matrix3d R = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  Transform X;
  X.R = R * X0.R;
  X.p = R * (X0.p - c_B) + c_B + shift;
  return X;
}

LocateSimSummary run_locate_sim(const control::DualArmModel& model, const LocateSimOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  LocateSimSummary s;
  s.object = o.object.name;
  const Transform X_BO = o.X_BO ? *o.X_BO : default_placement(model, o.object);
  s.X_BO_true = X_BO;
  const control::ServoObject object = servo_object(model, o.object, o.layout);
  const control::TaskTarget truth_target = control::desired_tool_poses(X_BO, object, o.servo.standoff_m);
  if (o.frame_cycles < 1) throw std::invalid_argument("frame_cycles must be >= 1");

  hostsim::PlantParams plant;
  plant.noise_std_rad = o.noise_std_rad;
  plant.seed = o.seed;
  const control::Vector15d q0 = observation_pose(model, o.back_m);
  hostsim::SimulatedRobot robot(model, plant, q0);

  const std::array<control::CameraIntrinsics, control::kNumArms> K{model.camera_intrinsics(Arm::kLeft),
                                                                   model.camera_intrinsics(Arm::kRight)};
  // The camera's frame period must not exceed the publishing period (one frame per publish).
  const double publish_hz = 1.0 / (plant.period_s * o.frame_cycles);
  WristCameras wrist = make_wrist_cameras(K, o.layout, o.effects, o.seed, publish_hz, true);
  auto& cameras = wrist.cameras;
  auto& pipelines = wrist.pipelines;
  // The mission, from the one factory, run in its locate state only: the scenario ends at the
  // alignment against the TRUE object (below), so the mission's own alignment rule never fires
  // and its locate timeout lies past the run. No F/T sensors: the locate phase reads none.
  NoForceSensors no_ft;
  MissionOptions mo;
  mo.servo = o.servo;
  mo.gate = o.gate;
  mo.period_s = plant.period_s;
  mo.mission.align_settle_s = std::numeric_limits<double>::infinity();
  mo.mission.supervisor.locate_timeout_s = o.max_time_s + 1.0;
  MissionDevices devices;
  devices.robot = &robot;
  devices.ft = &no_ft;
  devices.cameras = K;
  Mission mission = make_mission(model, o.object, o.layout, mo, devices, nullptr);
  if (!mission.cycle->initialize()) throw std::runtime_error("locate: no valid measurement from the simulated robot");
  const LocateCycle& cycle = mission.cycle->locate();
  vision::OperatorQueue no_operator;
  std::array<vision::ResultQueue, control::kNumArms> to_cycle;
  std::array<DelayLine<vision::VisionResult, 16, &vision::VisionResult::t_capture_ns>, control::kNumArms> delay;
  const auto latency_ns = static_cast<std::int64_t>(std::llround(o.latency_s * 1e9));
  for (auto& p : pipelines) p->start();

  const auto max_cycles = static_cast<std::uint64_t>(std::ceil(o.max_time_s / plant.period_s));
  const auto settle_cycles = static_cast<std::uint64_t>(std::ceil(o.settle_s / plant.period_s));
  std::uint64_t streak = 0;
  std::uint64_t published = 0;
  double wait_s_sum = 0.0;
  bool aligned = false;
  control::KinematicsData kin_true;
  LockstepRunOptions lo;
  lo.period_s = plant.period_s;
  lo.max_cycles = max_cycles;
  const std::uint64_t n = run_lockstep(lo, [&](const CycleClock& clock) {
    const std::uint64_t k = clock.n;
    const std::int64_t t_ns = clock.t_ns;
    if (k % static_cast<std::uint64_t>(o.frame_cycles) == 0) {
      // Publish this frame's scene from the true configuration, then wait for both results.
      control::forward_kinematics(model, robot.q_true(), kin_true);
      for (Arm arm : kArms) cameras[idx(arm)]->set_scene(kin_true.X_BC[idx(arm)].inverse() * X_BO, t_ns);
      ++published;
      const auto w0 = std::chrono::steady_clock::now();
      for (Arm arm : kArms) {
        vision::CameraPipeline& p = *pipelines[idx(arm)];
        for (;;) {
          const vision::PipelineStats st = p.stats();
          if (st.pushed + st.queue_full >= published) break;
          if (st.grab_errors > 0) throw std::runtime_error("locate: camera grab error");
          if (std::chrono::steady_clock::now() - w0 > std::chrono::seconds(10))
            throw std::runtime_error("locate: the vision pipeline did not deliver a frame within 10 s");
          std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
        vision::VisionResult r;
        while (p.results().try_pop(r)) (void)delay[idx(arm)].push(r);
      }
      wait_s_sum += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    }
    for (Arm arm : kArms) delay[idx(arm)].deliver(t_ns, latency_ns, to_cycle[idx(arm)]);
    const LocateCycleResult res = mission.cycle->step(clock, to_cycle[0], to_cycle[1], no_operator, false).locate;
    if (res.fault != CycleFault::kNone) {
      s.status = "fault";
      s.fault = res.fault == CycleFault::kControl ? "control" : to_string(res.fault);
      return false;
    }
    // Alignment against the TRUE object's desired poses, at the true configuration.
    control::forward_kinematics(model, robot.q_true(), kin_true);
    bool within = true;
    for (Arm arm : kArms) {
      const std::size_t a = idx(arm);
      const double pe = (kin_true.X_BT[a].p - truth_target.X_BT[a].p).norm();
      const double re = control::rotation_angle_between(kin_true.X_BT[a].R, truth_target.X_BT[a].R);
      s.arms[a] = {pe, re, kin_true.X_BT[a].p};
      within = within && pe <= o.tol_pos_m && re <= o.tol_rot_rad;
    }
    if (o.trace != nullptr && o.trace_every > 0 && k % static_cast<std::uint64_t>(o.trace_every) == 0) {
      LocateTraceSample ts;
      ts.t_s = static_cast<double>(t_ns) * 1e-9;
      for (Arm arm : kArms) {
        const std::size_t a = idx(arm);
        ts.e_p_m[a] = kin_true.X_BT[a].p - truth_target.X_BT[a].p;
        const Eigen::AngleAxisd aa(control::Matrix3d(kin_true.X_BT[a].R * truth_target.X_BT[a].R.transpose()));
        ts.e_R_rad[a] = aa.angle() * aa.axis();
      }
      o.trace->push_back(ts);
    }
    streak = within ? streak + 1 : 0;
    if (o.progress != nullptr && k % 500 == 0)
      std::fprintf(o.progress, "t=%.1f s  err L %.1f mm %.3f rad  R %.1f mm %.3f rad  measurements %llu\n",
                   static_cast<double>(t_ns) * 1e-9, s.arms[0].pos_err_m * 1e3, s.arms[0].rot_err_rad,
                   s.arms[1].pos_err_m * 1e3, s.arms[1].rot_err_rad,
                   static_cast<unsigned long long>(cycle.measurements()));
    if (streak >= settle_cycles) {
      aligned = true;
      s.aligned_after_s = static_cast<double>(k + 1 - streak) * plant.period_s;
      return false;
    }
    return true;
  });
  for (auto& p : pipelines) p->stop();

  s.cycles = n;
  s.simulated_time_s = static_cast<double>(n) * plant.period_s;
  if (s.status != "fault") s.status = aligned ? "aligned" : "not_aligned";
  if (cycle.filter().valid()) {
    s.estimate_err_m = (cycle.filter().estimate().p - X_BO.p).norm();
    s.estimate_err_rad = control::rotation_angle_between(cycle.filter().estimate().R, X_BO.R);
  }
  for (Arm arm : kArms) s.camera_intrinsics[idx(arm)] = cameras[idx(arm)]->intrinsics();
  s.frames = published;
  s.measurements = cycle.measurements();
  s.search_legs = cycle.search_legs();
  s.vision_rate_hz = s.simulated_time_s > 0.0
                         ? static_cast<double>(cycle.fresh_results()) / s.simulated_time_s / double{control::kNumArms}
                         : 0.0;
  s.vision_latency_ms = o.latency_s * 1e3;
  s.processing_ms_mean = published > 0 ? wait_s_sum / static_cast<double>(published) * 1e3 : 0.0;
  s.fov_active_cycles = cycle.fov_active_cycles();
  s.object_active_cycles = cycle.object_active_cycles();
  s.body_active_cycles = cycle.body_active_cycles();
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return s;
}

}  // namespace dualarm::sim
