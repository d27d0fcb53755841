#include <dualarm/firmware/run.hpp>

#include <dualarm/config/object.hpp>
#include <dualarm/config/robot_config.hpp>
#include <dualarm/config/tag_layout.hpp>
#include <dualarm/drivers/ati_can_port.hpp>
#include <dualarm/drivers/can_bus.hpp>
#include <dualarm/drivers/ft_port.hpp>
#include <dualarm/drivers/hsc_link.hpp>
#include <dualarm/drivers/rdt_port.hpp>
#include <dualarm/drivers/skeleton_link.hpp>
#include <dualarm/drivers/socketcan_bus.hpp>
#include <dualarm/drivers/udp.hpp>
#include <dualarm/firmware/locate_cycle.hpp>
#include <dualarm/firmware/mission.hpp>
#include <dualarm/firmware/mission_factory.hpp>
#include <dualarm/firmware/realtime.hpp>
#include <dualarm/firmware/runner.hpp>
#include <dualarm/firmware/telemetry.hpp>
#include <dualarm/firmware/timing.hpp>
#include <dualarm/vision/calibration.hpp>
#include <dualarm/vision/operator_pipeline.hpp>
#include <dualarm/vision/pipeline.hpp>
#include <dualarm/vision/v4l2_camera.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;
using control::MissionState;

namespace {

constexpr std::int64_t kPeriodNs = 2'000'000;
constexpr const char* kSide[2] = {"left", "right"};

std::string duration_text(int ms) {
  if (ms % 1000 == 0) return std::to_string(ms / 1000).append(" s");
  return std::to_string(ms).append(" ms");
}

class StepPrinter {
 public:
  StepPrinter(RunReport& report, std::FILE* out) : r_(report), out_(out) {}
  void ok(const std::string& name) { add(name, "ok", ""); }
  void warn(const std::string& name, const std::string& why) { add(name, "warning", why); }
  /// Records the refusal; the caller returns.
  void refuse(const std::string& name, const std::string& why) {
    add(name, "FAILED", why);
    r_.refused = name;
    r_.exit_code = kRunExitRefused;
  }

 private:
  void add(const std::string& name, const char* status, const std::string& detail) {
    r_.steps.push_back({name, status, detail});
    if (out_ == nullptr) return;
    if (detail.empty()) std::fprintf(out_, "dualarm run: %s: %s\n", name.c_str(), status);
    else std::fprintf(out_, "dualarm run: %s: %s: %s\n", name.c_str(), status, detail.c_str());
    std::fflush(out_);
  }
  RunReport& r_;
  std::FILE* out_;
};

struct Transition {
  double t_s = 0.0;
  MissionState from = MissionState::kLocate, to = MissionState::kLocate;
  control::OperatorEvent event = control::OperatorEvent::kNone;
  control::BreakCause cause = control::BreakCause::kNone;
};

}  // namespace

RunReport run_executive(const RunConfig& cfg, const RunOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunReport r;
  StepPrinter step(r, o.progress);
  step.ok("config " + cfg.path);

  // Robot model and object.
  std::unique_ptr<control::DualArmModel> model;
  const std::string model_name = "robot model (" +
                                 (cfg.robot_model.empty() ? std::string("built-in SDA10") : cfg.robot_model) + ")";
  try {
    model = std::make_unique<control::DualArmModel>(cfg.robot_model.empty() ? control::sda10_params()
                                                                            : config::load_robot_file(cfg.robot_model));
  } catch (const std::exception& e) {
    step.refuse(model_name, e.what());
    return r;
  }
  step.ok(model_name);
  config::ObjectParams object;
  control::TagLayout layout;
  const std::string object_name = "object (" + (cfg.object.file.empty() ? cfg.object.name : cfg.object.file) + ")";
  try {
    object = cfg.object.file.empty() ? config::built_in_object(cfg.object.name)
                                     : config::load_object_file(cfg.object.file);
    layout = cfg.object.tags.empty() ? config::built_in_tag_layout(cfg.object.name)
                                     : config::load_tag_layout_file(cfg.object.tags);
  } catch (const std::exception& e) {
    step.refuse(object_name, e.what());
    return r;
  }
  step.ok(object_name);

  // F/T sensors: start streaming, one sample within the timeout each.
  const double ft_timeout_s = static_cast<double>(cfg.ft.timeout_ms) * 1e-3;
  std::array<std::unique_ptr<drivers::RdtFtPort>, 2> rdt;
  std::array<std::unique_ptr<drivers::SocketCanBus>, 2> buses;
  std::array<std::unique_ptr<drivers::AtiCanFtPort>, 2> can;
  for (std::size_t a = 0; a < 2; ++a) {
    const RunFtSensorConfig& s = cfg.ft.sensors[a];
    std::string name = "ft.";
    name.append(kSide[a]);
    try {
      if (cfg.ft.transport == "rdt") {
        drivers::RdtPortConfig pc;
        pc.local = drivers::UdpEndpoint{0, 0};
        pc.sensor = drivers::parse_udp_endpoint(s.address, drivers::kRdtPort, name + ".address");
        pc.scale = drivers::RdtScale{cfg.ft.counts_per_force, cfg.ft.counts_per_torque};
        name.append(" (RDT ").append(drivers::to_string(pc.sensor)).append(")");
        rdt[a] = std::make_unique<drivers::RdtFtPort>(pc);
        try {
          rdt[a]->start(ft_timeout_s);
        } catch (const std::exception&) {
          step.refuse(name, "no samples within " + duration_text(cfg.ft.timeout_ms));
          return r;
        }
      } else {
        char base[8];
        std::snprintf(base, sizeof base, "0x%02x", static_cast<unsigned>(s.base_id));
        name.append(" (CAN ").append(s.interface_name).append(" base ").append(base).append(")");
        drivers::SocketCanOptions so;
        so.interface_name = s.interface_name;
        const auto ids = drivers::ati_can_answer_ids(s.base_id);
        buses[a] = std::make_unique<drivers::SocketCanBus>(so, ids);
        drivers::AtiCanPortOptions po;
        po.base = s.base_id;
        can[a] = std::make_unique<drivers::AtiCanFtPort>(*buses[a], po);
        can[a]->start();
        // A first sample within the timeout.
        control::FtMeasurement m;
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(cfg.ft.timeout_ms);
        bool got = false;
        while (!got && std::chrono::steady_clock::now() < deadline) {
          got = can[a]->read(m) == control::LinkStatus::kOk;
          if (!got) std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        if (!got) {
          step.refuse(name, "no samples within " + duration_text(cfg.ft.timeout_ms));
          return r;
        }
      }
    } catch (const std::exception& e) {
      step.refuse(name, e.what());
      return r;
    }
    step.ok(name);
  }
  drivers::FtSensorPort& ft_left = rdt[0] ? static_cast<drivers::FtSensorPort&>(*rdt[0]) : *can[0];
  drivers::FtSensorPort& ft_right = rdt[1] ? static_cast<drivers::FtSensorPort&>(*rdt[1]) : *can[1];
  drivers::DualFtSource ft(ft_left, ft_right);

  // Cameras: calibration, open, one frame.
  std::array<std::unique_ptr<control::CameraSource>, 2> cameras;
  std::array<control::CameraIntrinsics, 2> K{};
  for (std::size_t a = 0; a < 2; ++a) {
    const RunCameraConfig& c = cfg.cameras[a];
    const std::string name = std::string("cameras.").append(kSide[a]).append(" (").append(c.device).append(")");
    try {
      K[a] = vision::load_calibration_file(c.calibration);
      if (o.open_camera) {
        cameras[a] = o.open_camera(a, c, K[a]);
      } else {
        vision::V4l2CameraParams vp;
        vp.device = c.device;
        vp.width_px = c.width;
        vp.height_px = c.height;
        vp.rate_hz = c.fps;
        vp.intrinsics = K[a];
        cameras[a] = std::make_unique<vision::V4l2Camera>(vp);
      }
      if (!cameras[a]) throw std::runtime_error(c.device + ": could not be opened");
      control::GrayFrame frame;
      frame.allocate(c.width, c.height);
      const auto timeout_ns = static_cast<std::int64_t>(std::llround(o.camera_timeout_s * 1e9));
      const control::CameraStatus st = cameras[a]->grab(frame, timeout_ns);
      if (st != control::CameraStatus::kOk) {
        step.refuse(name,
                    st == control::CameraStatus::kNoFrame
                        ? "no frame within " + duration_text(static_cast<int>(std::lround(o.camera_timeout_s * 1e3)))
                        : std::string("grab error"));
        return r;
      }
    } catch (const std::exception& e) {
      step.refuse(name, e.what());
      return r;
    }
    step.ok(name);
  }

  // Skeleton stream: bind; no operator yet is only a warning.
  std::unique_ptr<drivers::UdpSkeletonSource> skeleton;
  {
    const std::string name = "skeleton (UDP " + cfg.skeleton.bind + ":" + std::to_string(cfg.skeleton.port) + " from " +
                             cfg.skeleton.source + ")";
    try {
      drivers::SkeletonLinkConfig sc;
      sc.local = drivers::parse_udp_endpoint(cfg.skeleton.bind, cfg.skeleton.port, "skeleton.bind");
      sc.local.port = cfg.skeleton.port;
      sc.source = drivers::parse_udp_endpoint(cfg.skeleton.source, 0, "skeleton.source");
      sc.max_age_ns = static_cast<std::int64_t>(cfg.skeleton.stale_ms) * 1'000'000;
      sc.timeout_ns = static_cast<std::int64_t>(cfg.skeleton.timeout_ms) * 1'000'000;
      skeleton = std::make_unique<drivers::UdpSkeletonSource>(sc);
    } catch (const std::exception& e) {
      step.refuse(name, e.what());
      return r;
    }
    control::SkeletonFrame f;
    bool seen = false;
    for (int i = 0; i < 100 && !seen; ++i) {
      seen = skeleton->read(f) == control::LinkStatus::kOk;
      if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (seen) step.ok(name);
    else step.warn(name, "no operator in view yet (the operator steps in later)");
  }

  // The cycle's objects (before the robot: the watchdog wants a command every period once the
  // session is open). The mission is built by the same factory as every simulated mission; only
  // the devices differ: the HSC link, the F/T drivers as mounted, the calibrated cameras.
  MissionOptions mo;
  mo.mission.supervisor = cfg.supervisor;
  mo.mission.teleop = cfg.teleop;
  mo.settings = cfg.grasp;
  mo.grasp.squeeze.setpoint_n = cfg.squeeze_setpoint_n;  // the simulated missions' defaults unless set
  mo.grasp.squeeze.gain_m_s_n = cfg.squeeze_gain_m_s_n;
  mo.period_s = static_cast<double>(kPeriodNs) * 1e-9;
  mo.stale_cycles_max = static_cast<int>(cfg.hsc.loss_cycles);
  MissionDevices devices;
  devices.ft = &ft;
  devices.cameras = K;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    const RunFtSensorConfig& sc = cfg.ft.sensors[a];
    devices.ft_mounts[a].X_FS = control::Transform{
        Eigen::AngleAxisd(sc.mount_yaw_deg * std::numbers::pi / 180.0, control::Vector3d::UnitZ()).toRotationMatrix(),
        control::Vector3d(0.0, 0.0, sc.mount_z_m)};
    devices.ft_mounts[a].tool = control::ToolLoad{sc.tool_mass_kg, sc.p_SCm_S};
  }

  drivers::HscLinkConfig lc;
  lc.local = drivers::UdpEndpoint{0, cfg.hsc.local_port};
  lc.session.loss_cycles = cfg.hsc.loss_cycles;
  std::unique_ptr<drivers::HscRobotLink> link;
  const std::string robot_name = "robot (HSC " + cfg.hsc.address + ")";
  try {
    lc.robot = drivers::parse_udp_endpoint(cfg.hsc.address, 0, "robot.hsc.address");
    link = std::make_unique<drivers::HscRobotLink>(lc);
  } catch (const std::exception& e) {
    step.refuse(robot_name, e.what());
    return r;
  }
  devices.robot = link.get();
  const std::string log_path = o.log_override.empty() ? cfg.log.csv : o.log_override;
  auto ring = std::make_unique<TelemetryRing>();
  std::unique_ptr<TelemetryLogger> logger;
  std::unique_ptr<MissionCycle> cycle;
  std::array<std::unique_ptr<vision::CameraPipeline>, 2> pipelines;
  auto op_pipeline = std::make_unique<vision::OperatorPipeline>(vision::OperatorPipelineParams{});
  if (!o.check_only) {
    try {
      if (!log_path.empty()) logger = std::make_unique<TelemetryLogger>(*ring, log_path);
    } catch (const std::exception& e) {
      step.refuse("log (" + log_path + ")", e.what());
      return r;
    }
    try {
      Mission mission = make_mission(*model, object, layout, mo, devices, logger ? ring.get() : nullptr);
      cycle = std::move(mission.cycle);
    } catch (const std::exception& e) {
      step.refuse(object_name, e.what());
      return r;
    }
    for (Arm arm : kArms) {
      const auto a = static_cast<std::size_t>(control::arm_index(arm));
      vision::PipelineParams pp;
      pp.arm = arm;
      pipelines[a] = std::make_unique<vision::CameraPipeline>(*cameras[a], layout, pp);
    }
  }

  // The cycle thread: real-time set-up (its report is printed after the robot's line, the order
  // of docs/run.md), the HSC connect right before cycling, then the cycle.
  RealtimeRequest rq;
  rq.policy = cfg.realtime.enforce && !o.no_rt_enforce ? RealtimePolicy::kEnforce : RealtimePolicy::kWarn;
  rq.lock_memory = cfg.realtime.lock_memory;
  rq.cpu_dma_latency_us = 0;
  rq.priority = cfg.realtime.priority;
  rq.cpu = cfg.realtime.cpu;
  std::string rt_name = "real-time (SCHED_FIFO " + std::to_string(rq.priority);
  if (rq.cpu >= 0) rt_name.append(", cpu ").append(std::to_string(rq.cpu));
  if (rq.lock_memory) rt_name.append(", mlockall");
  rt_name.append(", ").append(to_string(rq.policy)).append(")");

  std::array<Transition, 256> transitions{};
  std::size_t n_transitions = 0;
  // The cycle's own timing (wake latency against the configured budget at the end, misses).
  auto timing = std::make_unique<TimingStats>();
  timing->reset();
  // The pipelines start before the robot: from the HSC connect on, every period counts.
  for (auto& p : pipelines)
    if (p) p->start();
  if (!o.check_only) op_pipeline->start(*skeleton);
  run_on_cycle_thread(rq, [&](const RealtimeReport& rt) {
    try {
      link->connect(static_cast<double>(cfg.hsc.link_timeout_ms) * 1e-3);
    } catch (const std::exception&) {
      step.refuse(robot_name, "no answer within " + duration_text(cfg.hsc.link_timeout_ms));
      return;
    }
    step.ok(robot_name);
    if (rt.refused()) {
      (void)link->send_stop();
      step.refuse(rt_name, rt.first_failure() + " (--no-rt-enforce to run anyway)");
      return;
    }
    if (rt.any_failed()) step.warn(rt_name, rt.first_failure() + " (not enforced)");
    else step.ok(rt_name);
    if (o.check_only) {
      (void)link->send_stop();  // keep-alives only were sent; end the session
      return;
    }
    if (!cycle->initialize()) {
      (void)link->send_stop();
      step.refuse("cycle", "the robot gave no measurement");
      return;
    }
    step.ok("cycle (500 Hz)");
    r.cycled = true;

    double end_at = -1.0;
    bool flushed = false;
    r.stopped_by = "signal";
    RealtimeRunOptions ro;
    ro.period_s = static_cast<double>(kPeriodNs) * 1e-9;
    ro.stop = o.stop;
    r.cycles = run_realtime(ro, *timing, [&](const CycleClock& clock) noexcept {
      const MissionStep ms = cycle->step(clock, pipelines[0]->results(), pipelines[1]->results(),
                                         op_pipeline->commands(), true);
      if (ms.sup.changed && n_transitions < transitions.size())
        transitions[n_transitions++] = Transition{clock.t_s, ms.sup.previous, ms.sup.state, ms.sup.accepted,
                                                  ms.sup.cause};
      const MissionState s = ms.sup.state;
      const bool broke = s == MissionState::kSafeHold || s == MissionState::kStopped;
      if (broke && !flushed && logger && cfg.log.flush_on_fault) {
        logger->request_flush();
        flushed = true;
      }
      // kExit and kStopped end the run; kSafeHold keeps holding (squeeze on) until a signal.
      if ((s == MissionState::kExit || s == MissionState::kStopped) && end_at < 0.0) end_at = clock.t_s + o.linger_s;
      if (end_at >= 0.0 && clock.t_s >= end_at) {
        r.stopped_by = s == MissionState::kExit ? "mission" : "fault";
        return false;
      }
      if (o.max_time_s > 0.0 && clock.t_s >= o.max_time_s) {
        r.stopped_by = "max_time";
        return false;
      }
      return true;
    });
    (void)link->send_stop();
    r.missed_deadlines = timing->misses;
    r.late_cycles = timing->late;
  });

  for (auto& p : pipelines)
    if (p) p->stop();
  op_pipeline->stop();
  if (logger) {
    logger->stop();
    r.telemetry_written = logger->rows_written();
  }
  for (auto& p : rdt)
    if (p) (void)p->stop();
  if (r.cycled) {
    const control::Supervisor& sup = cycle->supervisor();
    r.final_state = control::to_string(sup.state());
    r.cause = control::to_string(sup.cause());
    r.reaction = control::to_string(sup.reaction());
    r.telemetry_dropped = cycle->telemetry_dropped();
    r.link_stale_periods = cycle->core().no_data_reads();
    r.link_lost_states = link->counters().lost;
    r.compute_p50_us = cycle->grasp().timing().compute.percentile_us(50.0);
    r.compute_p99_us = cycle->grasp().timing().compute.percentile_us(99.0);
    r.wake_p50_us = timing->wake.percentile_us(50.0);
    r.wake_p99_us = timing->wake.percentile_us(99.0);
    r.wake_max_us = static_cast<double>(timing->wake.max_ns()) * 1e-3;
    r.wake_budget_p99_us = cfg.realtime.wake_budget_p99_us;
    r.wake_budget_max_us = cfg.realtime.wake_budget_max_us;
    r.wake_within_budget = r.missed_deadlines == 0 && r.wake_p99_us <= r.wake_budget_p99_us &&
                           r.wake_max_us <= r.wake_budget_max_us;
    for (std::size_t i = 0; i < n_transitions; ++i) {
      const Transition& t = transitions[i];
      char buf[256];
      std::snprintf(buf, sizeof buf, "t = %7.2f s  %s -> %s%s%s", t.t_s, control::to_string(t.from),
                    control::to_string(t.to), t.event != control::OperatorEvent::kNone ? "  gesture " : "",
                    t.event != control::OperatorEvent::kNone ? control::to_string(t.event) : "");
      r.transitions.emplace_back(buf);
    }
    const bool fault = sup.state() == MissionState::kSafeHold || sup.state() == MissionState::kStopped;
    if (r.exit_code == kRunExitOk && fault) r.exit_code = kRunExitFault;
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

std::string run_report_json(const RunReport& r) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : r.steps) steps.push_back({{"step", s.name}, {"status", s.status}, {"detail", s.detail}});
  nlohmann::json j = {{"exit_code", r.exit_code}, {"refused", r.refused}, {"steps", steps}, {"cycled", r.cycled}};
  if (r.cycled) {
    j["final_state"] = r.final_state;
    j["cause"] = r.cause;
    j["reaction"] = r.reaction;
    j["transitions"] = r.transitions;
    j["stopped_by"] = r.stopped_by;
    j["cycles"] = r.cycles;
    j["missed_deadlines"] = r.missed_deadlines;
    j["late_cycles"] = r.late_cycles;
    j["telemetry_written"] = r.telemetry_written;
    j["telemetry_dropped"] = r.telemetry_dropped;
    j["compute_p50_us"] = r.compute_p50_us;
    j["compute_p99_us"] = r.compute_p99_us;
    j["wake_latency_us"] = {{"p50", r.wake_p50_us},
                            {"p99", r.wake_p99_us},
                            {"max", r.wake_max_us},
                            {"budget_p99", r.wake_budget_p99_us},
                            {"budget_max", r.wake_budget_max_us},
                            {"within_budget", r.wake_within_budget}};
    j["link_stale_periods"] = r.link_stale_periods;
    j["link_lost_states"] = r.link_lost_states;
  }
  j["wall_time_s"] = r.wall_time_s;
  return j.dump(2);
}

std::string run_report_text(const RunReport& r) {
  std::string s;
  if (!r.cycled) {
    s.append("dualarm run: ")
        .append(r.refused.empty() ? "start-up checks passed" : "refused by " + r.refused)
        .append("\n");
    return s;
  }
  char buf[512];
  std::snprintf(buf, sizeof buf, "dualarm run: final state %s (cause %s, reaction %s), stopped by %s\n",
                r.final_state.c_str(), r.cause.c_str(), r.reaction.c_str(), r.stopped_by.c_str());
  s.append(buf);
  for (const auto& t : r.transitions) s.append("  ").append(t).append("\n");
  std::snprintf(buf, sizeof buf,
                "  cycles %llu, missed deadlines %llu (late %llu), compute p50 %.1f us p99 %.1f us; telemetry rows "
                "%llu (dropped %llu); "
                "robot link: %llu periods without a new state, %llu states lost; wall time %.1f s\n",
                static_cast<unsigned long long>(r.cycles), static_cast<unsigned long long>(r.missed_deadlines),
                static_cast<unsigned long long>(r.late_cycles), r.compute_p50_us, r.compute_p99_us,
                static_cast<unsigned long long>(r.telemetry_written),
                static_cast<unsigned long long>(r.telemetry_dropped),
                static_cast<unsigned long long>(r.link_stale_periods),
                static_cast<unsigned long long>(r.link_lost_states), r.wall_time_s);
  s.append(buf);
  std::snprintf(
      buf, sizeof buf,
      "  wake latency p50 %.0f us, p99 %.0f us, max %.0f us (budget p99 <= %.0f us, max <= %.0f us, no miss): %s\n",
      r.wake_p50_us, r.wake_p99_us, r.wake_max_us, r.wake_budget_p99_us, r.wake_budget_max_us,
      r.wake_within_budget ? "within budget"
                           : "OVER BUDGET (this host is not fit to drive the robot: dualarm doctor, docs/realtime.md)");
  s.append(buf);
  return s;
}

}  // namespace dualarm::firmware
