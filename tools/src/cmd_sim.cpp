// `dualarm sim`: the main job on the built-in robot and simulator.
#include "commands.hpp"
#include "options.hpp"

#include <dualarm/config/robot_config.hpp>
#include <dualarm/sim/grasp_sim.hpp>
#include <dualarm/sim/builtin_operator.hpp>
#include <dualarm/sim/locate_sim.hpp>
#include <dualarm/sim/mission_sim.hpp>
#include <dualarm/tools/report.hpp>
#include <dualarm/sim/reach_sim.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>
#include <dualarm/config/tag_layout.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <vector>

namespace dualarm::tools {
using namespace dualarm::firmware;
using namespace dualarm::sim;
namespace {

struct SimArgs {
  std::string robot, target, log;
  bool json = false, realtime = false, quiet = false, enforce_rt = false;
  double duration_s = 30.0, settle_s = 1.0;
  double dead_time_min_ms = 100.0, dead_time_max_ms = 150.0, time_constant_ms = 50.0, noise_rad = 0.0;
  std::uint64_t seed = 1;
  int priority = 80, cpu = -1;
  std::string scenario, object = "cardboard_box", compensation = "on";
  std::vector<std::string> faults;
  double squeeze_n = 0.0, squeeze_gain = 8e-4;  // squeeze_n 0: the scenario's default
  double joint_speed_deg_s = 20.0;
  std::string load_estimate = "constant";
  bool wire = false;
  double link_timeout_ms = 40.0;
  std::string ft_transport = "rdt";
  std::string object_pose, tags;               // --scenario locate and the whole scenario
  std::string operator_file, record_operator;  // the whole scenario
  bool ground_truth_vision = false;            // the whole scenario and pick
  std::string report;                          // --report DIR
};

nlohmann::json to_json(const WireSummary& w) {
  nlohmann::json j;
  j["hsc"] = {{"sent", w.link.sent},
              {"accepted", w.link.accepted},
              {"foreign", w.link.foreign},
              {"malformed", w.link.malformed},
              {"duplicates", w.link.duplicates},
              {"old", w.link.old},
              {"lost", w.link.lost},
              {"missed_cycles", w.link.missed_cycles},
              {"rejected_writes", w.link.rejected},
              {"round_trip_mean_us", w.round_trip.mean_us()},
              {"round_trip_max_us", w.round_trip.max_us},
              {"max_gap_between_commands_ms", static_cast<double>(w.link.max_send_gap_ns) * 1e-6},
              {"max_gap_between_states_ms", static_cast<double>(w.link.max_state_gap_ns) * 1e-6}};
  j["bridge"] = {{"applied", w.bridge.applied},          {"underruns", w.bridge.underruns},
                 {"overflows", w.bridge.overflows},      {"foreign", w.bridge.foreign},
                 {"malformed", w.bridge.malformed},      {"timeouts", w.bridge.timeouts},
                 {"simulator_ticks", w.simulator_ticks}, {"simulator_late_ticks", w.simulator_late_ticks}};
  j["injected"] = {{"dropped", w.pipe_hsc.dropped},     {"duplicated", w.pipe_hsc.duplicated},
                   {"reordered", w.pipe_hsc.reordered}, {"corrupted", w.pipe_hsc.corrupted},
                   {"delayed", w.pipe_hsc.delayed},     {"spoofed", w.pipe_hsc.spoofed},
                   {"stopped", w.pipe_hsc.stopped}};
  if (w.has_ft) {
    for (control::Arm arm : control::kArms) {
      const auto a = static_cast<std::size_t>(control::arm_index(arm));
      const auto& f = w.ft[a];
      j["ft"][control::arm_name(arm)] = {{"received", f.received},
                                         {"lost", f.lost},
                                         {"out_of_order", f.out_of_order},
                                         {"malformed", f.malformed},
                                         {"foreign", f.foreign},
                                         {"stale_cycles", f.stale_cycles},
                                         {"records_sent", w.ft_server[a].records_sent}};
      if (w.ft_transport == "can") {
        j["ft"][control::arm_name(arm)].erase("records_sent");
        j["ft"][control::arm_name(arm)]["polls_sent"] = w.can[a].polls_sent;
        j["ft"][control::arm_name(arm)]["answered"] = w.can[a].answered;
        j["ft"][control::arm_name(arm)]["error_frames"] = w.can[a].error_frames;
      }
    }
    j["ft_transport"] = w.ft_transport;
  }
  return j;
}

nlohmann::json to_json(const SimSummary& s) {
  nlohmann::json j;
  j["status"] = s.converged ? "ok" : (s.fault != "none" ? "fault" : "not_converged");
  j["converged"] = s.converged;
  j["time_to_converge_s"] = s.time_to_converge_s;
  j["simulated_time_s"] = s.simulated_time_s;
  j["wall_time_s"] = s.wall_time_s;
  j["mode"] = s.realtime ? "realtime" : "lockstep";
  j["cycles"] = s.cycles;
  j["fault"] = s.fault;
  for (control::Arm arm : control::kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    j[control::arm_name(arm)] = {{"position_error_m", s.final_error[a].position_error_m},
                                 {"rotation_error_rad", s.final_error[a].rotation_error_rad}};
  }
  j["max_position_error_after_converge_m"] = s.max_error_after_converge_m;
  j["cycle"] = {{"compute_p50_us", s.compute_p50_us},
                {"compute_p99_us", s.compute_p99_us},
                {"compute_max_us", s.compute_max_us},
                {"deadline_misses", s.deadline_misses},
                {"deadline_late", s.deadline_late},
                {"velocity_limited_cycles", s.velocity_limited_cycles},
                {"position_limited_cycles", s.position_limited_cycles}};
  if (s.realtime) {
    j["cycle"]["wake_latency_p50_us"] = s.wake_p50_us;
    j["cycle"]["wake_latency_p99_us"] = s.wake_p99_us;
    j["cycle"]["wake_latency_max_us"] = s.wake_max_us;
    j["cycle"]["period_min_us"] = s.period_min_us;
    j["cycle"]["period_max_us"] = s.period_max_us;
    j["realtime_setup"] = s.realtime_setup;
  }
  j["telemetry"] = {{"rows_written", s.telemetry_written}, {"rows_dropped", s.telemetry_dropped}};
  if (s.wire) {
    j["mode"] = "wire";
    j["wire"] = to_json(s.wire_summary);
  }
  return j;
}

void print_text(const SimSummary& s) {
  std::printf("dualarm sim (%s): %s\n",
              s.wire       ? "wire"
              : s.realtime ? "realtime"
                           : "lockstep",
              s.converged ? "converged" : (s.fault != "none" ? ("FAULT: " + s.fault).c_str() : "NOT converged"));
  if (s.converged) std::printf("  time to converge     %.3f s (simulated)\n", s.time_to_converge_s);
  std::printf("  simulated / wall     %.3f s / %.3f s, %llu cycles\n", s.simulated_time_s, s.wall_time_s,
              static_cast<unsigned long long>(s.cycles));
  for (control::Arm arm : control::kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    std::printf("  %-5s final error    %.3f mm, %.5f rad\n", control::arm_name(arm),
                s.final_error[a].position_error_m * 1e3, s.final_error[a].rotation_error_rad);
  }
  std::printf("  compute per cycle    p50 %.1f us, p99 %.1f us, max %.1f us\n", s.compute_p50_us, s.compute_p99_us,
              s.compute_max_us);
  if (s.realtime) {
    std::printf("  wake latency         p50 %.0f us, p99 %.0f us, max %.0f us\n", s.wake_p50_us, s.wake_p99_us,
                s.wake_max_us);
    std::printf("  period               min %.0f us, max %.0f us\n", s.period_min_us, s.period_max_us);
    std::printf("  real-time set-up:\n%s", s.realtime_setup.c_str());
  }
  std::printf("  deadline misses      %llu (%llu finished after the next deadline, the rest skipped)\n",
              static_cast<unsigned long long>(s.deadline_misses), static_cast<unsigned long long>(s.deadline_late));
  std::printf("  limits active        velocity %llu cycles, position %llu cycles\n",
              static_cast<unsigned long long>(s.velocity_limited_cycles),
              static_cast<unsigned long long>(s.position_limited_cycles));
  if (s.telemetry_written + s.telemetry_dropped > 0)
    std::printf("  telemetry            %llu rows written, %llu dropped\n",
                static_cast<unsigned long long>(s.telemetry_written),
                static_cast<unsigned long long>(s.telemetry_dropped));
  if (s.wire) std::printf("%s", describe(s.wire_summary).c_str());
}

nlohmann::json to_json(const GraspSimSummary& s) {
  nlohmann::json faults = nlohmann::json::array();
  for (const auto& f : s.faults)
    faults.push_back(
        {{"code", f.code}, {"cause", f.cause}, {"t_s", f.t_s}, {"detected_after_ms", f.detected_after_ms}});
  return {{"status", s.status},
          {"scenario", s.scenario},
          {"object", s.object},
          {"faults", faults},
          {"cycle_fault", s.cycle_fault},
          {"grasped", s.grasped},
          {"lifted", s.lifted},
          {"completed", s.completed},
          {"squeeze_error_rms_n", s.squeeze_error_rms_n},
          {"squeeze_error_max_n", s.squeeze_error_max_n},
          {"pose_error_final_m", s.pose_error_final_m},
          {"pose_error_final_rad", s.pose_error_final_rad},
          {"slip_m", s.slip_m},
          {"weight_estimate_n", s.weight_estimate_n},
          {"weight_true_n", s.weight_true_n},
          {"t_grasp_s", s.t_grasp_s},
          {"t_lift_s", s.t_lift_s},
          {"simulated_time_s", s.simulated_time_s},
          {"wall_time_s", s.wall_time_s},
          {"cycles", s.cycles},
          {"cycle", {{"compute_p50_us", s.compute_p50_us}, {"compute_p99_us", s.compute_p99_us}}},
          {"telemetry", {{"rows_written", s.telemetry_written}, {"rows_dropped", s.telemetry_dropped}}},
          {"mode", s.wire ? "wire" : "lockstep"},
          {"deadline_misses", s.deadline_misses},
          {"wire", s.wire ? to_json(s.wire_summary) : nlohmann::json(nullptr)}};
}

nlohmann::json to_json(const LocateSimSummary& s) {
  nlohmann::json j = {
      {"status", s.status},
      {"scenario", "locate"},
      {"object", s.object},
      {"aligned_after_s", s.aligned_after_s < 0.0 ? nlohmann::json(nullptr) : nlohmann::json(s.aligned_after_s)},
      {"object_position_m", {s.X_BO_true.p.x(), s.X_BO_true.p.y(), s.X_BO_true.p.z()}},
      {"estimate_error_mm", s.estimate_err_m * 1e3},
      {"estimate_error_rad", s.estimate_err_rad},
      {"camera_image_px",
       {{"left", {s.camera_intrinsics[0].width_px, s.camera_intrinsics[0].height_px}},
        {"right", {s.camera_intrinsics[1].width_px, s.camera_intrinsics[1].height_px}}}},
      {"vision_rate_hz", s.vision_rate_hz},
      {"vision_latency_ms", s.vision_latency_ms},
      {"vision_wall_ms_per_frame", s.processing_ms_mean},
      {"frames", s.frames},
      {"measurements", s.measurements},
      {"search_legs", s.search_legs},
      {"potentials_active_cycles",
       {{"fov", s.fov_active_cycles}, {"object", s.object_active_cycles}, {"body", s.body_active_cycles}}},
      {"simulated_time_s", s.simulated_time_s},
      {"wall_time_s", s.wall_time_s},
      {"cycles", s.cycles}};
  for (control::Arm arm : control::kArms) {
    const auto& a = s.arms[static_cast<std::size_t>(control::arm_index(arm))];
    j["arms"][control::arm_name(arm)] = {{"position_error_mm", a.pos_err_m * 1e3},
                                         {"orientation_error_rad", a.rot_err_rad},
                                         {"position_m", {a.p_BT.x(), a.p_BT.y(), a.p_BT.z()}}};
  }
  if (!s.fault.empty()) j["fault"] = s.fault;
  return j;
}

control::Transform parse_object_pose(const std::string& text) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = text.find(',', pos);
    const std::string item = text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(x))
      throw std::invalid_argument("--object-pose '" + text +
                                  "': six numbers x,y,z [m],roll,pitch,yaw [deg], or random");
    v.push_back(x);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (v.size() != 6)
    throw std::invalid_argument("--object-pose '" + text + "': six numbers x,y,z [m],roll,pitch,yaw [deg], or random");
  const double d = std::numbers::pi / 180.0;
  control::Transform X;
  X.R = (Eigen::AngleAxisd(v[5] * d, control::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(v[4] * d, control::Vector3d::UnitY()) *
         Eigen::AngleAxisd(v[3] * d, control::Vector3d::UnitX()))
            .toRotationMatrix();
  X.p = control::Vector3d(v[0], v[1], v[2]);
  return X;
}

int run_locate(const SimArgs& args, const control::DualArmModel& model) {
  LocateSimOptions o;
  const bool is_file = args.object.find('/') != std::string::npos || args.object.find(".yaml") != std::string::npos;
  o.object = is_file ? config::load_object_file(args.object) : config::built_in_object(args.object);
  if (!args.tags.empty()) {
    o.layout = config::load_tag_layout_file(args.tags);
  } else if (!is_file) {
    o.layout = config::built_in_tag_layout(args.object);
  } else {
    throw std::invalid_argument("--object " + args.object + ": an object file needs --tags FILE (its tag layout)");
  }
  if (args.object_pose == "random") {
    o.X_BO = random_placement(model, o.object, args.seed);
  } else if (!args.object_pose.empty()) {
    o.X_BO = parse_object_pose(args.object_pose);
  }
  o.seed = args.seed;
  o.progress = args.quiet ? nullptr : stderr;
  const LocateSimSummary s = run_locate_sim(model, o);
  if (args.json) {
    std::printf("%s\n", to_json(s).dump(2).c_str());
  } else {
    std::printf("dualarm sim --scenario locate --object %s: %s\n", s.object.c_str(), s.status.c_str());
    if (s.aligned_after_s >= 0.0) std::printf("  aligned after        %.3f s (simulated)\n", s.aligned_after_s);
    for (control::Arm arm : control::kArms) {
      const auto& a = s.arms[static_cast<std::size_t>(control::arm_index(arm))];
      std::printf("  %-5s tool error     %.3f mm, %.4f rad (against the true contact's pre-grasp pose)\n",
                  control::arm_name(arm), a.pos_err_m * 1e3, a.rot_err_rad);
    }
    std::printf("  object estimate      %.3f mm, %.4f rad off the truth\n", s.estimate_err_m * 1e3, s.estimate_err_rad);
    std::printf("  vision               %.1f Hz per camera, latency %.0f ms (simulated), %.1f ms wall per frame pair\n",
                s.vision_rate_hz, s.vision_latency_ms, s.processing_ms_mean);
    std::printf("  %.2f s simulated in %.2f s\n", s.simulated_time_s, s.wall_time_s);
  }
  return s.status == "aligned" ? 0 : 1;
}

// The whole scenario (no --scenario): locate, grasp, home, the operator, release, exit.
int run_mission(const SimArgs& args, const control::DualArmModel& model) {
  MissionSimOptions o;
  const bool is_file = args.object.find('/') != std::string::npos || args.object.find(".yaml") != std::string::npos;
  o.object = is_file ? config::load_object_file(args.object) : config::built_in_object(args.object);
  if (!args.tags.empty()) o.layout = config::load_tag_layout_file(args.tags);
  else if (!is_file) o.layout = config::built_in_tag_layout(args.object);
  else throw std::invalid_argument("--object " + args.object + ": an object file needs --tags FILE (its tag layout)");
  if (args.object_pose == "random") o.X_BO = random_placement(model, o.object, args.seed);
  else if (!args.object_pose.empty()) o.X_BO = parse_object_pose(args.object_pose);
  o.seed = args.seed;
  o.compensation = args.compensation == "on";
  o.cycle.squeeze.setpoint_n = args.squeeze_n > 0.0 ? args.squeeze_n : 20.0;
  o.cycle.squeeze.gain_m_s_n = args.squeeze_gain;
  o.cycle.squeeze.open_loop = args.squeeze_gain == 0.0;
  o.cycle.load.mode = args.load_estimate == "online" ? control::LoadEstimatorMode::kOnline
                                                     : control::LoadEstimatorMode::kConstant;
  o.cycle.cycle.control.joint_velocity_limit_rad_s = args.joint_speed_deg_s * std::numbers::pi / 180.0;
  o.world.plant.dead_time_min_s = args.dead_time_min_ms * 1e-3;
  o.world.plant.dead_time_max_s = args.dead_time_max_ms * 1e-3;
  o.world.plant.time_constant_s = args.time_constant_ms * 1e-3;
  o.world.plant.noise_std_rad = args.noise_rad;
  for (auto& sensor : o.world.sensors) sensor.seed = args.seed;
  for (const auto& f : args.faults) o.faults.push_back(parse_fault(f));
  std::sort(o.faults.begin(), o.faults.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  o.log_path = args.log;
  o.progress = args.quiet ? nullptr : stderr;
  o.ground_truth_vision = args.ground_truth_vision;

  // The operator: a script (YAML), a recording (CSV), or the built-in script; none for pick.
  std::unique_ptr<hostsim::SimulatedOperator> simulated;
  std::unique_ptr<hostsim::ReplayedOperator> replayed;
  const std::string& f = args.operator_file;
  o.pick = args.scenario == "pick";
  if (o.pick) {
    if (!f.empty()) throw std::invalid_argument("--operator: the pick scenario has no operator");
  } else if (!f.empty() && f.size() > 4 && f.compare(f.size() - 4, 4, ".csv") == 0) {
    replayed = std::make_unique<hostsim::ReplayedOperator>(hostsim::load_skeleton_recording(f));
    const auto& rec = replayed->recording();
    o.operator_feed = {
        replayed.get(), [p = replayed.get()](std::int64_t t) { p->advance_to(t); },
        rec.t_available_ns.empty() ? 0.0 : static_cast<double>(rec.t_available_ns.back() - rec.start_ns) * 1e-9, f};
  } else {
    hostsim::OperatorScript script = f.empty() ? hostsim::parse_operator_script(
                                                     kBuiltInMissionOperatorYaml,
                                                     "built-in operator (config/operators/mission.yaml)")
                                               : hostsim::load_operator_script(f);
    simulated = std::make_unique<hostsim::SimulatedOperator>(script);
    o.operator_feed = {simulated.get(), [p = simulated.get()](std::int64_t t) { p->advance_to(t); },
                       simulated->duration_s(), f.empty() ? std::string("built-in") : f};
    if (!args.record_operator.empty()) hostsim::write_skeleton_recording(args.record_operator, simulated->record());
  }
  const MissionSummary s = run_mission_sim(model, o);
  nlohmann::json j;
  j["scenario"] = o.pick ? "pick" : "mission";
  j["status"] = s.status;
  j["object"] = s.object;
  j["operator"] = s.operator_name;
  j["final_state"] = s.final_state;
  j["loop_break"] = {{"cause", s.cause}, {"reaction", s.reaction}};
  for (std::size_t i = 0; i < control::kNumMissionStates; ++i)
    j["time_in_state_s"][control::to_string(static_cast<control::MissionState>(i))] = s.time_in_state_s[i];
  for (const auto& tr : s.transitions)
    j["transitions"].push_back(
        {{"t_s", tr.t_s}, {"from", tr.from}, {"to", tr.to}, {"gesture", tr.event}, {"cause", tr.cause}});
  j["squeeze_error_n"] = {{"rms", s.squeeze_error_rms_n}, {"max", s.squeeze_error_max_n}};
  j["tracking_error"] = {{"rms_m", s.tracking_error_rms_m},
                         {"max_m", s.tracking_error_max_m},
                         {"rms_rad", s.tracking_error_rms_rad},
                         {"max_rad", s.tracking_error_max_rad},
                         {"commanded_travel_m", s.operator_travel_m}};
  for (std::size_t i = 1; i < s.gestures.size(); ++i)
    j["gestures"][control::to_string(static_cast<control::OperatorEvent>(i))] = s.gestures[i];
  j["gestures"]["ignored_by_state"] = s.gestures_ignored;
  j["faults"] = nlohmann::json::array();
  for (const auto& fault : s.faults) {
    nlohmann::json fj = {{"code", fault.code}, {"t_s", fault.t_s}};
    if (!fault.cause.empty()) fj["cause"] = fault.cause;
    if (fault.detected_after_ms >= 0.0) fj["detected_after_ms"] = fault.detected_after_ms;
    j["faults"].push_back(fj);
  }
  j["weight_n"] = {{"estimate", s.weight_estimate_n}, {"true", s.weight_true_n}};
  j["vision_estimate_error_m"] = s.estimate_err_m;
  j["simulated_time_s"] = s.simulated_time_s;
  j["wall_time_s"] = s.wall_time_s;
  j["cycles"] = s.cycles;
  j["cycle"] = {{"compute_p50_us", s.compute_p50_us}, {"compute_p99_us", s.compute_p99_us}};
  j["telemetry"] = {{"rows_written", s.telemetry_written}, {"rows_dropped", s.telemetry_dropped}};
  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    if (o.pick)
      std::printf(
          "dualarm sim --scenario pick --object %s (locate, grasp, the setpoints sequence): %s, final state %s\n",
          s.object.c_str(), s.status.c_str(), s.final_state.c_str());
    else
      std::printf("dualarm sim --object %s (the whole scenario, operator %s): %s, final state %s\n", s.object.c_str(),
                  s.operator_name.c_str(), s.status.c_str(), s.final_state.c_str());
    if (s.cause != "none") std::printf("  loop break           %s -> %s\n", s.cause.c_str(), s.reaction.c_str());
    std::printf("  time in state       ");
    for (std::size_t i = 0; i < control::kNumMissionStates; ++i)
      if (s.time_in_state_s[i] > 0.0)
        std::printf(" %s %.1f s", control::to_string(static_cast<control::MissionState>(i)), s.time_in_state_s[i]);
    std::printf("\n");
    for (const auto& tr : s.transitions)
      std::printf("  %7.2f s  %-9s -> %-9s%s%s\n", tr.t_s, tr.from.c_str(), tr.to.c_str(),
                  tr.event != "none" ? "  gesture " : "", tr.event != "none" ? tr.event.c_str() : "");
    std::printf("  squeeze error        rms %.2f N, max %.2f N (while carried)\n", s.squeeze_error_rms_n,
                s.squeeze_error_max_n);
    std::printf(
        "  tracking error       rms %.1f mm / %.3f rad, max %.1f mm / %.3f rad (object against the operator's "
        "command)\n",
        s.tracking_error_rms_m * 1e3, s.tracking_error_rms_rad, s.tracking_error_max_m * 1e3, s.tracking_error_max_rad);
    std::printf("  weight               estimate %.2f N, true %.2f N\n", s.weight_estimate_n, s.weight_true_n);
    for (const auto& fault : s.faults) std::printf("  FAULT %-14s at %.3f s\n", fault.code.c_str(), fault.t_s);
    std::printf("  %.1f s simulated in %.1f s, %llu cycles\n", s.simulated_time_s, s.wall_time_s,
                static_cast<unsigned long long>(s.cycles));
  }
  return s.status == "completed" ? 0 : 1;
}

int run_scenario(const SimArgs& args, const control::DualArmModel& model) {
  if (args.scenario == "locate") return run_locate(args, model);
  if (args.scenario == "mission" || args.scenario == "pick") return run_mission(args, model);
  GraspSimOptions o;
  o.scenario = args.scenario;
  const bool is_file = args.object.find('/') != std::string::npos || args.object.find(".yaml") != std::string::npos;
  o.object = is_file ? config::load_object_file(args.object) : config::built_in_object(args.object);
  if (!is_file && args.scenario == "tilt") o.object = config::with_plate(o.object);
  if (!is_file && args.scenario == "sinusoid") o.object = config::with_loose_ball(o.object);
  o.compensation = args.compensation == "on";
  o.cycle.load.mode = args.load_estimate == "online" ? control::LoadEstimatorMode::kOnline
                                                     : control::LoadEstimatorMode::kConstant;
  // Heavy loads (the plate, the loose ball) need a firmer squeeze, as the paper raised it to 60 N.
  o.cycle.squeeze.setpoint_n = args.squeeze_n > 0.0                                       ? args.squeeze_n
                               : (args.scenario == "tilt" || args.scenario == "sinusoid") ? 40.0
                                                                                          : 20.0;
  o.cycle.cycle.control.joint_velocity_limit_rad_s = args.joint_speed_deg_s * std::numbers::pi / 180.0;
  o.cycle.squeeze.gain_m_s_n = args.squeeze_gain;
  o.cycle.squeeze.open_loop = args.squeeze_gain == 0.0;
  for (const auto& f : args.faults) o.faults.push_back(parse_fault(f));
  std::sort(o.faults.begin(), o.faults.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  o.world.plant.dead_time_min_s = args.dead_time_min_ms * 1e-3;
  o.world.plant.dead_time_max_s = args.dead_time_max_ms * 1e-3;
  o.world.plant.time_constant_s = args.time_constant_ms * 1e-3;
  o.world.plant.noise_std_rad = args.noise_rad;
  o.world.plant.seed = args.seed;
  for (auto& sensor : o.world.sensors) sensor.seed = args.seed;
  o.log_path = args.log;
  o.progress = args.quiet ? nullptr : stderr;
  o.wire = args.wire;
  o.wire_options.seed = args.seed;
  o.wire_options.loss_cycles = static_cast<std::uint32_t>(std::max(1.0, std::round(args.link_timeout_ms / 2.0)));
  o.wire_options.ft_transport = args.ft_transport;
  const GraspSimSummary s = run_grasp_sim(model, o);
  if (args.json) {
    std::printf("%s\n", to_json(s).dump(2).c_str());
  } else {
    std::printf("dualarm sim --scenario %s --object %s: %s\n", s.scenario.c_str(), s.object.c_str(), s.status.c_str());
    std::printf("  grasped %s at %.2f s, lifted %s, completed %s, %.1f s simulated in %.2f s\n",
                s.grasped ? "yes" : "no", s.t_grasp_s, s.lifted ? "yes" : "no", s.completed ? "yes" : "no",
                s.simulated_time_s, s.wall_time_s);
    std::printf("  squeeze error        rms %.2f N, max %.2f N\n", s.squeeze_error_rms_n, s.squeeze_error_max_n);
    std::printf("  object pose error    %.2f mm, %.4f rad (true object against its target)\n",
                s.pose_error_final_m * 1e3, s.pose_error_final_rad);
    std::printf("  slip in the grasp    %.2f mm\n", s.slip_m * 1e3);
    std::printf("  weight               estimate %.2f N, true %.2f N\n", s.weight_estimate_n, s.weight_true_n);
    for (const auto& f : s.faults)
      std::printf(
          "  FAULT %-14s at %.3f s%s\n", f.code.c_str(), f.t_s,
          f.detected_after_ms >= 0.0 ? (", " + std::to_string(f.detected_after_ms) + " ms after onset").c_str() : "");
    if (s.cycle_fault != "none") std::printf("  cycle fault          %s\n", s.cycle_fault.c_str());
    if (s.wire) {
      std::printf("  deadline misses      %llu\n", static_cast<unsigned long long>(s.deadline_misses));
      std::printf("%s", describe(s.wire_summary).c_str());
    }
  }
  return s.status == "ok" ? 0 : 1;
}

int run(const SimArgs& args) {
  const control::DualArmModel model(load_robot(args.robot));
  if (!args.scenario.empty() && args.scenario != "reach") return run_scenario(args, model);
  // No scenario: the whole scenario, unless a reach is asked for (--target, --realtime, or --wire alone).
  if (args.scenario.empty() && args.target.empty() && !args.realtime && !args.wire) return run_mission(args, model);
  SimOptions o;
  if (args.target.empty()) {
    o.target = default_target(model);
  } else {
    const config::TargetPair t = config::load_target_file(args.target);
    o.target.X_BT = t.X_BT;
  }
  o.cycle.control.joint_velocity_limit_rad_s = args.joint_speed_deg_s * std::numbers::pi / 180.0;
  o.plant.dead_time_min_s = args.dead_time_min_ms * 1e-3;
  o.plant.dead_time_max_s = args.dead_time_max_ms * 1e-3;
  o.plant.time_constant_s = args.time_constant_ms * 1e-3;
  o.plant.noise_std_rad = args.noise_rad;
  o.plant.seed = args.seed;
  if (auto e = hostsim::validate(o.plant)) throw std::invalid_argument("plant " + e->field + ": " + e->message);
  o.log_path = args.log;
  o.realtime = args.realtime;
  o.realtime_request.policy = args.enforce_rt ? RealtimePolicy::kEnforce : RealtimePolicy::kWarn;
  o.realtime_request.priority = args.priority;
  o.realtime_request.cpu = args.cpu;
  o.max_duration_s = args.duration_s;
  o.settle_s = args.settle_s;
  o.progress = args.quiet ? nullptr : stderr;
  o.wire = args.wire;
  o.wire_options.seed = args.seed;
  o.wire_options.loss_cycles = static_cast<std::uint32_t>(std::max(1.0, std::round(args.link_timeout_ms / 2.0)));
  for (const auto& f : args.faults) {
    InjectedFault fault = parse_fault(f);
    if (!is_wire_fault(fault.kind))
      throw std::invalid_argument("--fault " + fault.kind + ": world faults need a grasp --scenario");
    if (!args.wire) throw std::invalid_argument("--fault " + fault.kind + ": a wire fault needs --wire");
    o.wire_options.faults.push_back(fault);
  }
  const SimSummary s = run_sim(model, o);
  if (s.realtime_refused) {
    std::fprintf(stderr, "dualarm sim: refused to run: %s\n", s.fault.c_str());
    return 3;
  }
  if (args.json) {
    std::printf("%s\n", to_json(s).dump(2).c_str());
  } else {
    print_text(s);
  }
  return s.converged ? 0 : 1;
}

// ---- run metadata (LOG.meta.json) and --report: one self-contained block (docs/reports.md) ----

RunMetadata sim_metadata(const SimArgs& a) {
  RunMetadata m;
  // As run(): no --scenario is the whole scenario unless --target, --realtime or --wire ask for a reach.
  const bool reach = a.scenario == "reach" || (a.scenario.empty() && (!a.target.empty() || a.realtime || a.wire));
  m.scenario = reach ? "reach (free motion)" : a.scenario.empty() ? "mission" : a.scenario;
  if (!reach) m.object = a.object;
  if (m.scenario == "mission") m.gains.emplace_back("operator", a.operator_file.empty() ? "built-in" : a.operator_file);
  m.mode = a.wire ? "wire" : a.realtime ? "realtime" : "lockstep";
  m.seed = a.seed;
  m.faults = a.faults;
  const auto g = [&m](const std::string& k, double v, const std::string& unit) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    m.gains.emplace_back(k, unit.empty() ? std::string(buf) : std::string(buf).append(" ").append(unit));
  };
  g("joint speed limit", a.joint_speed_deg_s, "deg/s");
  if (!reach && a.scenario != "locate") {
    const bool heavy = a.scenario == "tilt" || a.scenario == "sinusoid";
    g("squeeze set-point eta_s", a.squeeze_n > 0.0 ? a.squeeze_n : heavy ? 40.0 : 20.0, "N");
    g("K_f (before the stiffness cap)", a.squeeze_gain, "m/s/N");
    g("zeta_f", control::SqueezeParams{}.zeta_f, "");
    m.gains.emplace_back("load compensation", a.compensation);
    m.gains.emplace_back("load estimate", a.load_estimate);
  }
  g("dead time min", a.dead_time_min_ms, "ms");
  g("dead time max", a.dead_time_max_ms, "ms");
  g("time constant", a.time_constant_ms, "ms");
  g("joint noise", a.noise_rad, "rad");
  m.command_line = current_command_line();
  return m;
}

int run_with_report(SimArgs& a) {
  if (!a.report.empty()) {
    if (a.scenario == "locate") throw std::invalid_argument("--report: the locate scenario writes no telemetry log");
    std::filesystem::create_directories(a.report);
    if (a.log.empty()) a.log = (std::filesystem::path(a.report) / "run.csv").string();
  }
  if (!a.log.empty() && a.scenario != "locate") write_run_metadata(a.log, sim_metadata(a));
  const int rc = run(a);
  if (a.report.empty() || rc == 3) return rc;
  ReportOptions ro;
  ro.log_path = a.log;
  ro.out_dir = a.report;
  ro.progress = a.quiet ? nullptr : stderr;
  const ReportResult r = write_report(ro);
  std::fprintf(stderr, "dualarm sim: report %s\n", r.html_path.c_str());
  return rc;
}

}  // namespace

void add_sim_command(CLI::App& app, CommandContext& ctx) {
  auto a = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sim",
      "The paper's whole scenario through the real 500 Hz cycle against the simulated robot, object, "
      "sensors, cameras and operator (lockstep); or one part of it with --scenario");
  cmd->add_option("--target", a->target,
                  "target YAML file: left/right tool poses in the base frame (default: built-in)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--robot", a->robot, "robot model YAML file (default: the built-in Motoman SDA10)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", a->json, "print the summary as JSON on stdout");
  cmd->add_option("--log", a->log, "write the per-cycle CSV telemetry to this file");
  cmd->add_flag("--realtime", a->realtime, "run against the wall clock at 500 Hz instead of lockstep");
  cmd->add_option("--duration-s", a->duration_s, "give up after this much simulated time [s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--settle-s", a->settle_s, "converged = within 1 mm / 0.01 rad for this long [s]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--dead-time-min-ms", a->dead_time_min_ms, "robot dead time, arms folded [ms]")
      ->capture_default_str();
  cmd->add_option("--dead-time-max-ms", a->dead_time_max_ms, "robot dead time, arms stretched [ms]")
      ->capture_default_str();
  cmd->add_option("--time-constant-ms", a->time_constant_ms, "robot first-order time constant [ms]")
      ->capture_default_str();
  cmd->add_option("--noise-rad", a->noise_rad, "joint measurement noise, standard deviation [rad]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", a->seed, "seed of the simulator's noise")->capture_default_str();
  cmd->add_option("--priority", a->priority, "SCHED_FIFO priority of the cycle thread with --realtime")
      ->capture_default_str()
      ->check(CLI::Range(1, 99));
  cmd->add_option("--cpu", a->cpu, "pin the cycle thread to this CPU with --realtime (-1: no pinning)")
      ->capture_default_str();
  cmd->add_flag("--enforce-rt", a->enforce_rt, "with --realtime: refuse to run if any real-time set-up step fails");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  cmd->add_option(
         "--scenario", a->scenario,
         "default (no --scenario): the paper's whole scenario (locate, grasp, home, the scripted operator's "
         "teleoperation, pause, home, release, exit; = mission). Else: reach (home to --target, the default "
         "with --target, --realtime or --wire), grasp, setpoints (Fig. 19), tilt (Fig. 21, adds the 2.3 kg plate), "
         "sinusoid (Fig. 22, adds the loose 0.9 kg ball), locate (visual servoing to the pre-grasp alignment), "
         "pick (locate, grasp and the setpoints sequence end to end, no operator)")
      ->check(CLI::IsMember({"mission", "pick", "reach", "grasp", "setpoints", "tilt", "sinusoid", "locate"}));
  cmd->add_option("--operator", a->operator_file,
                  "the whole scenario: the operator, a script (YAML, config/operators/) or a recorded stream (CSV); "
                  "default: the built-in config/operators/mission.yaml");
  cmd->add_flag(
      "--ground-truth-vision", a->ground_truth_vision,
      "the whole scenario and pick: locate from the simulator's true plane poses (the planes a camera "
      "would see) instead of rendered frames through the two vision pipelines; faster, for what comes after locate");
  cmd->add_option("--record-operator", a->record_operator,
                  "the whole scenario: write the scripted operator's stream to this CSV (replay it with --operator)");
  cmd->add_option("--object-pose", a->object_pose,
                  "with --scenario locate: the object pose x,y,z [m],roll,pitch,yaw [deg] in the base frame, or "
                  "'random' (a reachable placement drawn with --seed); default: between the pads at home");
  cmd->add_option("--tags", a->tags, "with --scenario locate: tag layout YAML (default: the built-in object's)");
  cmd->add_option(
         "--object", a->object,
         "object for --scenario: cardboard_box, plastic_tub, large_ball, cooler, plastic_bucket, or a YAML file")
      ->capture_default_str();
  cmd->add_option("--compensation", a->compensation, "load compensation (eq. 16) for --scenario")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--joint-speed-deg-s", a->joint_speed_deg_s,
                  "joint velocity limit of the controller [deg/s] (the paper's 20; at most the robot's own)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--squeeze-n", a->squeeze_n,
                  "squeeze set-point eta_s per pad for --scenario [N] (default 20; 40 for tilt and sinusoid)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--squeeze-gain", a->squeeze_gain,
                  "integral force gain K_f for --scenario [m/s per N], capped for stiff objects; 0 = open loop")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--load-estimate", a->load_estimate,
                  "weight estimate for --scenario: constant (the paper: latched once after lift) or online (low-pass, "
                  "beyond the paper)")
      ->check(CLI::IsMember({"constant", "online"}))
      ->capture_default_str();
  cmd->add_option("--fault", a->faults,
                  "inject a fault at T s, repeatable: world faults (the whole scenario and the grasp scenarios) "
                  "slip@T, crush@T, ft-stale@T, ft-bias@T, object-gone@T (the object is taken away), robot-silent@T "
                  "(lockstep: the robot stops answering), ft-nan@T (lockstep: non-finite samples from the left "
                  "sensor); wire faults (with --wire) wire-loss@T, wire-delay@T, wire-reorder@T, wire-duplicate@T, "
                  "wire-corrupt@T, wire-spoof@T, rdt-stop@T, can-stop@T, hsc-stop@T");
  cmd->add_flag("--wire", a->wire,
                "run the simulator behind the real protocols (HSC and ATI RDT over UDP on loopback, in its own "
                "thread and clock) and the cycle through the real drivers on the wall clock at 500 Hz");
  cmd->add_option("--ft-transport", a->ft_transport,
                  "with --wire and --scenario: the F/T sensors over ATI RDT (UDP) or ATI NETCANOEM (CAN, one bus per "
                  "wrist, on the in-process CAN transport)")
      ->check(CLI::IsMember({"rdt", "can"}))
      ->capture_default_str();
  cmd->add_option("--link-timeout-ms", a->link_timeout_ms,
                  "with --wire: silence after which the link declares loss, both ways (the real robot's budget is "
                  "40 ms; a host that is not real-time may need more)")
      ->check(CLI::Range(2.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--report", a->report,
                  "after the run, write its report (figures, index.html) to this folder (docs/reports.md); implies a "
                  "log (DIR/run.csv unless --log is given)");
  cmd->callback([a, &ctx] { ctx.exit_code = run_with_report(*a); });
}

}  // namespace dualarm::tools
