// The whole scenario (Fig. 11) in lockstep: it completes for every Table I object with the built-in
// operator, a replayed recording of the operator gives the identical log, and every loop break
// leads to its reaction in simulation (slip, crush, stale sensor, object not found, tracking lost).
#include <dualarm/control/robot_model.hpp>
#include <dualarm/firmware/builtin_operator.hpp>
#include <dualarm/firmware/mission.hpp>
#include <dualarm/hostsim/objects.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>
#include <dualarm/hostsim/tag_layout.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace dualarm::firmware {
namespace {

using control::MissionState;

const control::DualArmModel& sda10() {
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
    o.object = hostsim::built_in_object(object);
    o.layout = hostsim::built_in_tag_layout(object);
    op = std::make_unique<hostsim::SimulatedOperator>(hostsim::parse_operator_script(script_yaml, "test script"));
    o.operator_feed = {op.get(), [p = op.get()](std::int64_t t) { p->advance_to(t); }, op->duration_s(), "test"};
    o.effects.supersample = 1;  // faster rendering; the locate tests cover supersampled frames
  }
  MissionSummary go() const { return run_mission_sim(sda10(), o); }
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
  const std::vector<std::string> expected = {"locate", "approach", "squeeze", "lift",    "home",     "ready", "teleop",
                                             "pause",  "teleop",   "home",    "ready",   "release", "released", "exit"};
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

TEST(Mission, SlipDuringTeleoperationHoldsAndKeepsTheSqueeze) {
  MissionRun r("cardboard_box", kTeleopOnly);
  r.o.faults = {{"slip", 2.0}};
  r.o.faults_from = MissionState::kTeleop;
  const MissionSummary s = r.go();
  EXPECT_EQ(s.status, "loop_break");
  EXPECT_EQ(s.final_state, "safe_hold");
  EXPECT_EQ(s.cause, "slip");
  EXPECT_EQ(s.reaction, "hold_keep_squeeze");
  ASSERT_FALSE(s.transitions.empty());
  EXPECT_EQ(s.transitions.back().from, "teleop");
  ASSERT_FALSE(s.faults.empty());
  EXPECT_EQ(s.faults.front().code, "slip");
  EXPECT_GE(s.faults.front().detected_after_ms, 0.0);
  EXPECT_LT(s.faults.front().detected_after_ms, 500.0);
}

TEST(Mission, CrushEasesTheSqueeze) {
  MissionRun r("cardboard_box", kTeleopOnly);
  r.o.faults = {{"crush", 1.0}};
  r.o.faults_from = MissionState::kTeleop;
  r.o.log_path = mission_tmp("crush.csv");
  const MissionSummary s = r.go();
  EXPECT_EQ(s.cause, "crush");
  EXPECT_EQ(s.reaction, "ease_squeeze");
  // After the break the set-point is eased to half of what it was (the log's last row).
  const std::string log = read_whole_file(r.o.log_path);
  const std::size_t last = log.rfind('\n', log.size() - 2);
  std::stringstream row(log.substr(last + 1));
  const std::string header = log.substr(0, log.find('\n'));
  std::vector<std::string> names, values;
  {
    std::stringstream hs(header);
    for (std::string v; std::getline(hs, v, ',');) names.push_back(v);
    for (std::string v; std::getline(row, v, ',');) values.push_back(v);
  }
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
  r.o.faults = {{"ft-stale", 1.0}};
  r.o.faults_from = MissionState::kTeleop;
  const MissionSummary s = r.go();
  EXPECT_EQ(s.cause, "sensor_fault");
  EXPECT_EQ(s.reaction, "hold_position");
  EXPECT_EQ(s.final_state, "safe_hold");
}

TEST(Mission, ARobotThatFallsSilentStopsTheMission) {
  MissionRun r("cardboard_box", kTeleopOnly);
  r.o.faults = {{"robot-silent", 1.0}};
  r.o.faults_from = MissionState::kTeleop;
  const MissionSummary s = r.go();
  EXPECT_EQ(s.status, "loop_break");
  EXPECT_EQ(s.final_state, "stopped");
  EXPECT_EQ(s.cause, "robot_link_lost");
  EXPECT_EQ(s.reaction, "stop");
  ASSERT_GE(s.transitions.size(), 2u);
  const MissionTransition& teleop = s.transitions[s.transitions.size() - 2];
  ASSERT_EQ(teleop.to, "teleop");
  // Stale after 20 missed periods (40 ms): the break comes within a few cycles of that.
  const double after_s = s.transitions.back().t_s - (teleop.t_s + 1.0);
  EXPECT_GT(after_s, 0.035);
  EXPECT_LT(after_s, 0.060);
}

TEST(Mission, AnObjectOutOfViewIsNotFound) {
  MissionRun r("cardboard_box", kTeleopOnly);
  control::Transform far;
  far.p = {0.2, 1.5, 0.2};  // beside the robot, outside every camera's view
  r.o.X_BO = far;
  r.o.mission.supervisor.locate_timeout_s = 2.0;
  const MissionSummary s = r.go();
  EXPECT_EQ(s.status, "loop_break");
  EXPECT_EQ(s.cause, "object_not_found");
  EXPECT_EQ(s.reaction, "hold_position");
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
  const MissionSummary s = r.go();
  const std::vector<std::string> visited = states_visited(s);
  const std::vector<std::string> expected = {"locate", "approach", "squeeze", "lift", "home", "ready", "teleop", "pause"};
  EXPECT_EQ(visited, expected);
  EXPECT_EQ(s.final_state, "pause");
  for (const auto& v : visited) EXPECT_NE(v, "release");
  EXPECT_EQ(s.cause, "none");
}

}  // namespace
}  // namespace dualarm::firmware

namespace dualarm::firmware {
namespace {

// `sim --scenario pick` (the Vision issue): locate, grasp and the setpoints sequence end to end.
TEST(MissionPick, LocatesGraspsAndRunsTheSetpointsSequence) {
  MissionSimOptions o;
  // The cardboard box (and the large ball) complete; the plastic tub, the plastic bucket and the
  // cooler end in a slip loop break (docs/vision.md, "The pick scenario").
  o.object = hostsim::built_in_object("cardboard_box");
  o.layout = hostsim::built_in_tag_layout("cardboard_box");
  o.effects.supersample = 1;
  o.pick = true;
  const MissionSummary s = run_mission_sim(sda10(), o);
  EXPECT_EQ(s.status, "completed") << s.final_state << " " << s.cause;
  const std::vector<std::string> expected = {"locate", "approach", "squeeze", "lift", "home", "ready"};
  EXPECT_EQ(states_visited(s), expected);
  EXPECT_TRUE(s.faults.empty());
  // Held through the motions: well inside the paper's +-10 N band of Fig. 20 (a lost squeeze
  // would be about 20 N rms); the setpoints scenario, grasped from the true pose, gives 2.4 N.
  EXPECT_LT(s.squeeze_error_rms_n, 5.0);
  // The three waypoints are each held (6 + 7 + 6 s) after being reached.
  EXPECT_GT(s.time_in_state_s[static_cast<std::size_t>(MissionState::kReady)], 19.0);
  EXPECT_NEAR(s.weight_estimate_n, s.weight_true_n, 0.1 * s.weight_true_n);
}

}  // namespace
}  // namespace dualarm::firmware
