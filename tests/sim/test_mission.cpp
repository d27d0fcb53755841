// The whole scenario (Fig. 11) in lockstep: it completes for every Table I object with the built-in
// operator, a replayed recording of the operator gives the identical log, and every loop break
// leads to its reaction in simulation (slip, crush, stale sensor, object not found, tracking lost).
#include <dualarm/control/robot_model.hpp>
#include <dualarm/sim/builtin_operator.hpp>
#include <dualarm/tools/cli.hpp>
#include <dualarm/sim/mission_sim.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>
#include <dualarm/config/tag_layout.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace dualarm::firmware {
using namespace dualarm::sim;
using namespace dualarm::tools;
namespace {

using control::MissionState;

const control::DualArmModel& mission_sda10() {
  static const control::DualArmModel m(control::sda10_params());
  return m;
}

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string mission_tmp(const std::string& name) { return ::testing::TempDir() + "dualarm_mission_" + name; }

// A run of the whole scenario with an operator script; keeps the operator alive for the run.
struct MissionRun {
  MissionSimOptions o;
  std::unique_ptr<hostsim::SimulatedOperator> op;
  explicit MissionRun(const std::string& object, const std::string& script_yaml = kBuiltInMissionOperatorYaml) {
    o.object = config::built_in_object(object);
    o.layout = config::built_in_tag_layout(object);
    op = std::make_unique<hostsim::SimulatedOperator>(hostsim::parse_operator_script(script_yaml, "test script"));
    o.operator_feed = {op.get(), [p = op.get()](std::int64_t t) { p->advance_to(t); }, op->duration_s(), "test"};
    o.effects.supersample = 1;  // faster rendering; the locate tests cover supersampled frames
  }
  MissionSummary go() const { return run_mission_sim(mission_sda10(), o); }
};

std::vector<std::string> states_visited(const MissionSummary& s) {
  std::vector<std::string> v{"locate"};
  for (const auto& t : s.transitions) v.push_back(t.to);
  return v;
}

class MissionEveryObject : public ::testing::TestWithParam<std::string> {};

TEST_P(MissionEveryObject, TheWholeScenarioCompletes) {
#ifdef DUALARM_SANITIZE
  if (GetParam() != "cardboard_box") GTEST_SKIP() << "one object under the sanitizers (CI time); all five in Release";
#endif
  MissionRun r(GetParam());
  const MissionSummary s = r.go();
  EXPECT_EQ(s.status, "completed") << s.object << ": " << s.final_state << ", " << s.cause;
  const std::vector<std::string> expected = {"locate", "approach", "squeeze", "lift",  "home",    "ready",    "teleop",
                                             "pause",  "teleop",   "home",    "ready", "release", "released", "exit"};
  EXPECT_EQ(states_visited(s), expected);
  // The gestures of the built-in script: start, resume, exit (kicks); one pause; home and release.
  EXPECT_EQ(s.gestures[static_cast<std::size_t>(control::OperatorEvent::kKick)], 3u);
  EXPECT_EQ(s.gestures[static_cast<std::size_t>(control::OperatorEvent::kHandsTogether)], 1u);
  EXPECT_EQ(s.gestures[static_cast<std::size_t>(control::OperatorEvent::kHandsApart)], 2u);
  EXPECT_TRUE(s.faults.empty()) << s.faults.front().code;
  // Held firmly and followed the operator.
  EXPECT_LT(s.squeeze_error_rms_n, 2.0);
  EXPECT_GT(s.operator_travel_m, 0.1);
  EXPECT_LT(s.tracking_error_max_m, 0.08);
  EXPECT_LT(s.tracking_error_rms_m, 0.03);
  EXPECT_NEAR(s.weight_estimate_n, s.weight_true_n, 0.1 * s.weight_true_n);
  EXPECT_LT(s.estimate_err_m, 0.01);
  EXPECT_GT(s.time_in_state_s[static_cast<std::size_t>(MissionState::kTeleop)], 5.0);
}

INSTANTIATE_TEST_SUITE_P(TableI, MissionEveryObject,
                         ::testing::Values("cardboard_box", "plastic_tub", "large_ball", "cooler", "plastic_bucket"));

TEST(Mission, ReplayingARecordedOperatorGivesTheIdenticalLog) {
#ifdef DUALARM_SANITIZE
  GTEST_SKIP() << "determinism is checked in Release (two full runs; CI time)";
#endif
  MissionRun live("cardboard_box");
  live.o.log_path = mission_tmp("live.csv");
  const hostsim::SkeletonRecording rec = live.op->record();
  const std::string rec_path = mission_tmp("operator.csv");
  hostsim::write_skeleton_recording(rec_path, rec);
  const MissionSummary a = live.go();
  ASSERT_EQ(a.status, "completed");

  MissionRun replay("cardboard_box");
  auto replayed = std::make_unique<hostsim::ReplayedOperator>(hostsim::load_skeleton_recording(rec_path));
  replay.o.operator_feed = {replayed.get(), [p = replayed.get()](std::int64_t t) { p->advance_to(t); },
                            live.op->duration_s(), "replay"};
  replay.o.log_path = mission_tmp("replay.csv");
  const MissionSummary b = replay.go();
  ASSERT_EQ(b.status, "completed");
  const std::string la = read_whole_file(live.o.log_path), lb = read_whole_file(replay.o.log_path);
  EXPECT_GT(la.size(), 1000000u);
  EXPECT_TRUE(la == lb) << "the replayed operator's log differs from the live one";
  EXPECT_EQ(a.cycles, b.cycles);
  // The log carries the supervisor's state and the object's command.
  const std::string header = la.substr(0, la.find('\n'));
  EXPECT_NE(header.find(",sup_state,obj_cmd_x"), std::string::npos);
}

// A short operator: takes the holding posture, starts, moves, and keeps moving.
constexpr const char* kTeleopOnly = R"(rate_hz: 30
seed: 3
noise_m: 0.004
latency_s: 0.04
steps:
  - {action: stand, duration_s: 1.0}
  - {action: move_hands, duration_s: 1.5, transition_s: 0.8}
  - {action: kick_left, duration_s: 0.8}
  - {action: move_hands, duration_s: 3.0, translation_m: [0.06, 0.0, 0.0]}
  - {action: move_hands, duration_s: 3.0, translation_m: [-0.06, 0.04, 0.0]}
  - {action: hold, duration_s: 6.0}
)";

// A run whose world fault `kind` comes `t_s` after the supervisor enters `from` (a log if
// `log_name` is given). Vision from the simulator's truth: these tests are about what comes after
// locate (the cameras' path: MissionEveryObject, MissionPick, the locate tests).
MissionSummary run_with_fault(const char* kind, double t_s, MissionState from, MissionRun& r,
                              const std::string& log_name = "") {
  r.o.ground_truth_vision = true;
  r.o.faults = {{kind, t_s}};
  r.o.faults_from = from;
  if (!log_name.empty()) r.o.log_path = mission_tmp(log_name);
  return r.go();
}

// The loop broke with `cause` (out of state `from`, if given), the supervisor reacted with
// `reaction` and ended in `final_state`.
void expect_break(const MissionSummary& s, const char* cause, const char* reaction, const char* final_state,
                  const char* from = nullptr) {
  EXPECT_EQ(s.status, "loop_break");
  EXPECT_EQ(s.cause, cause);
  EXPECT_EQ(s.reaction, reaction);
  EXPECT_EQ(s.final_state, final_state);
  if (from == nullptr) return;
  ASSERT_FALSE(s.transitions.empty());
  EXPECT_EQ(s.transitions.back().from, from);
}

// One CSV line split at its commas.
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> v;
  std::stringstream ss(line);
  for (std::string x; std::getline(ss, x, ',');) v.push_back(x);
  return v;
}

TEST(Mission, SlipDuringTeleoperationHoldsAndKeepsTheSqueeze) {
  MissionRun r("cardboard_box", kTeleopOnly);
  const MissionSummary s = run_with_fault("slip", 2.0, MissionState::kTeleop, r);
  expect_break(s, "slip", "hold_keep_squeeze", "safe_hold", "teleop");
  ASSERT_FALSE(s.faults.empty());
  EXPECT_EQ(s.faults.front().code, "slip");
  EXPECT_GE(s.faults.front().detected_after_ms, 0.0);
  EXPECT_LT(s.faults.front().detected_after_ms, 500.0);
}

TEST(Mission, CrushEasesTheSqueeze) {
  MissionRun r("cardboard_box", kTeleopOnly);
  const MissionSummary s = run_with_fault("crush", 1.0, MissionState::kTeleop, r, "crush.csv");
  expect_break(s, "crush", "ease_squeeze", "safe_hold");
  // After the break the set-point is eased to half of what it was (the log's last row).
  const std::string log = read_whole_file(r.o.log_path);
  const std::size_t last = log.rfind('\n', log.size() - 2);
  const std::vector<std::string> names = csv_fields(log.substr(0, log.find('\n')));
  const std::vector<std::string> values = csv_fields(log.substr(last + 1));
  ASSERT_EQ(names.size(), values.size());
  double set_l = -1.0, set_r = -1.0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "squeeze_setpoint_l_n") set_l = std::stod(values[i]);
    if (names[i] == "squeeze_setpoint_r_n") set_r = std::stod(values[i]);
  }
  // eta_s 20 N eased to 10 N; the pads' set-points add the (compensated) weight split.
  EXPECT_LT(set_l + set_r, 2.0 * 20.0 * 0.5 + 2.0 * s.weight_true_n);
  EXPECT_GT(set_l + set_r, 0.0);
}

TEST(Mission, AStaleSensorHoldsThePoses) {
  MissionRun r("cardboard_box", kTeleopOnly);
  expect_break(run_with_fault("ft-stale", 1.0, MissionState::kTeleop, r), "sensor_fault", "hold_position", "safe_hold");
}

// Someone takes the object away during the approach: the pads stop after their travel limit
// (GraspCycleOptions::approach_travel_max_m, 50 mm at the mission's 6 mm/s: ~8.3 s), long before
// the 25 s approach timeout, and hold there: they never close on air.
TEST(Mission, AnObjectTakenAwayDuringTheApproachFailsTheGrasp) {
  MissionRun r("cardboard_box", kTeleopOnly);
  const MissionSummary s = run_with_fault("object-gone", 0.3, MissionState::kApproach, r);
  expect_break(s, "grasp_failed", "hold_position", "safe_hold", "approach");
  const double in_approach = s.time_in_state_s[static_cast<std::size_t>(MissionState::kApproach)];
  EXPECT_GT(in_approach, 0.05 / 0.006 - 1.0);
  EXPECT_LT(in_approach, 0.05 / 0.006 + 1.0);
  EXPECT_LT(in_approach, r.o.mission.supervisor.approach_timeout_s);
}

// Taken away while held: both pads lose their contact force at once; contact_lost (3 cycles of
// normal force under 2 N) fires, and the pads hold where they are instead of closing on air.
TEST(Mission, AnObjectTakenAwayWhileHeldIsAContactLoss) {
  MissionRun r("cardboard_box", kTeleopOnly);
  const MissionSummary s = run_with_fault("object-gone", 1.0, MissionState::kTeleop, r);
  expect_break(s, "contact_lost", "hold_position", "safe_hold");
  // Slip's support rule fires in the same cycle (the supervisor ranks contact lost first).
  const auto lost = std::find_if(s.faults.begin(), s.faults.end(),
                                 [](const DetectedFault& f) { return f.code == "contact_lost"; });
  ASSERT_NE(lost, s.faults.end());
  EXPECT_LE(lost->detected_after_ms, 10.0);
}

// Non-finite F/T samples (lockstep: no driver drops them, as the RDT and CAN drivers do) reach
// the cycle: the monitor calls them invalid input (a sensor fault), the supervisor holds the poses,
// and not one non-finite command or increment is logged, i.e. sent.
TEST(Mission, NonFiniteForceSamplesHoldAndNeverReachTheRobot) {
  MissionRun r("cardboard_box", kTeleopOnly);
  expect_break(run_with_fault("ft-nan", 1.0, MissionState::kTeleop, r, "ft_nan.csv"), "sensor_fault", "hold_position",
               "safe_hold");
  std::ifstream in(r.o.log_path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> names = csv_fields(line);
  std::vector<std::size_t> commanded;  // q_cmd_* and dq_* columns
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i].rfind("q_cmd_", 0) == 0 || names[i].rfind("dq_", 0) == 0) commanded.push_back(i);
  ASSERT_EQ(commanded.size(), 30u);
  std::size_t rows = 0, bad = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> v = csv_fields(line);
    ++rows;
    for (std::size_t c : commanded)
      if (c >= v.size() || !std::isfinite(std::stod(v[c]))) ++bad;
  }
  EXPECT_GT(rows, 1000u);
  EXPECT_EQ(bad, 0u);
}

// A lift the arms cannot reach (0.9 m): the object's command climbs, the pads stop at their
// limits, the lift never completes, and after motion_timeout_s the supervisor holds the object
// where it is with the squeeze kept.
TEST(Mission, AnUnreachableLiftIsATargetNotReached) {
  MissionRun r("cardboard_box", kTeleopOnly);
  r.o.ground_truth_vision = true;
  r.o.mission.lift_m = 0.9;
  r.o.mission.supervisor.motion_timeout_s = 6.0;
  const MissionSummary s = r.go();
  expect_break(s, "target_not_reached", "hold_keep_squeeze", "safe_hold", "lift");
  EXPECT_NEAR(s.time_in_state_s[static_cast<std::size_t>(MissionState::kLift)], 6.0, 0.01);
  EXPECT_TRUE(s.faults.empty()) << s.faults.front().code;  // held throughout: no slip, no crush
}

TEST(Mission, AnObjectOutOfViewIsNotFound) {
  MissionRun r("cardboard_box", kTeleopOnly);
  control::Transform far;
  far.p = {0.2, 1.5, 0.2};  // beside the robot, outside every camera's view
  r.o.X_BO = far;
  r.o.mission.supervisor.locate_timeout_s = 2.0;
  const MissionSummary s = r.go();
  expect_break(s, "object_not_found", "hold_position", "safe_hold");
  ASSERT_EQ(s.transitions.size(), 1u);
  EXPECT_NEAR(s.transitions[0].t_s, 2.0, 0.01);
  EXPECT_DOUBLE_EQ(s.time_in_state_s[static_cast<std::size_t>(MissionState::kApproach)], 0.0);
}

TEST(Mission, TrackingLostDuringTeleoperationPausesAndNeverReleases) {
  constexpr const char* kLoss = R"(rate_hz: 30
seed: 4
noise_m: 0.004
latency_s: 0.04
steps:
  - {action: stand, duration_s: 1.0}
  - {action: move_hands, duration_s: 1.5, transition_s: 0.8}
  - {action: kick_left, duration_s: 0.8}
  - {action: move_hands, duration_s: 2.0, translation_m: [0.05, 0.0, 0.0]}
  - {action: lost, duration_s: 2.0}
  - {action: stand, duration_s: 3.0}
)";
  MissionRun r("cardboard_box", kLoss);
  r.o.ground_truth_vision = true;  // about teleoperation
  const MissionSummary s = r.go();
  const std::vector<std::string> visited = states_visited(s);
  const std::vector<std::string> expected = {"locate", "approach", "squeeze", "lift",
                                             "home",   "ready",    "teleop",  "pause"};
  EXPECT_EQ(visited, expected);
  EXPECT_EQ(s.final_state, "pause");
  for (const auto& v : visited) EXPECT_NE(v, "release");
  EXPECT_EQ(s.cause, "none");
}

// `dualarm sim --ground-truth-vision`: the whole scenario with the built-in operator, from the
// command line, to exit.
TEST(Mission, TheCommandLineRunsTheWholeScenarioWithGroundTruthVision) {
  std::vector<std::string> args{"dualarm", "sim", "--ground-truth-vision", "--quiet", "--json"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  ::testing::internal::CaptureStdout();
  const int rc = run_cli(static_cast<int>(argv.size()), argv.data());
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["status"], "completed");
  // The estimate is the truth itself (the cameras' path ends some 10 um off).
  EXPECT_LT(j["vision_estimate_error_m"].get<double>(), 1e-9);
}

}  // namespace
}  // namespace dualarm::firmware

namespace dualarm::firmware {
namespace {

// `sim --scenario pick` (the Vision issue): locate, grasp and the setpoints sequence end to end.
TEST(MissionPick, LocatesGraspsAndRunsTheSetpointsSequence) {
  MissionSimOptions o;
  // Every Table I object completes (docs/vision.md, "The pick scenario"); the widest two have their
  // own test below.
  o.object = config::built_in_object("cardboard_box");
  o.layout = config::built_in_tag_layout("cardboard_box");
  o.effects.supersample = 1;
  o.pick = true;
#if defined(DUALARM_SANITIZE)
  o.ground_truth_vision = true;  // CI time: MissionEveryObject runs the cameras under the sanitizers
#endif
  const MissionSummary s = run_mission_sim(mission_sda10(), o);
  EXPECT_EQ(s.status, "completed") << s.final_state << " " << s.cause;
  const std::vector<std::string> expected = {"locate", "approach", "squeeze", "lift", "home", "ready"};
  EXPECT_EQ(states_visited(s), expected);
  EXPECT_TRUE(s.faults.empty());
  // Held through the motions: well inside the paper's +-10 N band of Fig. 20 (a lost squeeze
  // would be about 20 N rms); measured 0.27 N.
  EXPECT_LT(s.squeeze_error_rms_n, 1.0);
  // The three waypoints are each held (6 + 7 + 6 s) after being reached.
  EXPECT_GT(s.time_in_state_s[static_cast<std::size_t>(MissionState::kReady)], 19.0);
  EXPECT_NEAR(s.weight_estimate_n, s.weight_true_n, 0.1 * s.weight_true_n);
}

// The two widest objects take the last waypoint (25 deg about the vertical, 6 cm right and down)
// with a wrist joint inside its limit margin. With eq. 11's coupled joint-limit repulsion the held
// object was pushed 2.4 cm off that waypoint onto the table and slipped (a slip loop break at
// 50.3 / 50.7 s); the null-space repulsion (ClosedChainLimits::kNullSpace) holds it. Ground-truth
// vision: the cameras are not what this tests.
TEST(MissionPick, TheWidestObjectsHoldTheLastWaypointNearAJointLimit) {
  for (const char* name : {"plastic_tub", "plastic_bucket"}) {
    MissionSimOptions o;
    o.object = config::built_in_object(name);
    o.layout = config::built_in_tag_layout(name);
    o.pick = true;
    o.ground_truth_vision = true;
    const MissionSummary s = run_mission_sim(mission_sda10(), o);
    EXPECT_EQ(s.status, "completed") << name << ": " << s.final_state << " " << s.cause;
    EXPECT_TRUE(s.faults.empty()) << name;
    EXPECT_LT(s.squeeze_error_rms_n, 1.0) << name;
    EXPECT_GT(s.time_in_state_s[static_cast<std::size_t>(MissionState::kReady)], 19.0) << name;
  }
}

}  // namespace
}  // namespace dualarm::firmware
