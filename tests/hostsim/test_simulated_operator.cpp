// The simulated operator (hostsim/simulated_operator.hpp): script loading and its errors, body
// plausibility, determinism, the gesture postures, move_hands' rigid motion, dropouts and loss,
// recording -> replay bit-identical, the shipped scripts, and the stream server end to end
// through the UDP driver in another joint set.
#include <dualarm/drivers/skeleton_link.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>
#include <dualarm/hostsim/skeleton_server.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <poll.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace dualarm::hostsim {
namespace {

using control::LinkStatus;
using control::SkeletonFrame;
using control::SkeletonJoint;
using control::Vector3d;

constexpr std::int64_t kMs = 1'000'000;

// A script with the given steps; `head` adds top-level fields (noise_m defaults to 0 unless given).
std::string script_text(const std::string& steps, const std::string& head = "") {
  std::string s = "rate_hz: 30\nseed: 7\nlatency_s: 0.04\nstance: {p_KP_K: [0.0, 0.0, 2.4], height_m: 1.75}\n";
  if (head.find("noise_m") == std::string::npos) s.append("noise_m: 0.0\n");
  s.append(head).append("steps:\n").append(steps);
  return s;
}

// The time at fraction `f` of step i [ns from t0].
std::int64_t at(const SimulatedOperator& op, std::size_t i, double f) {
  const double t = op.step_start_s(i) + f * (op.step_start_s(i + 1) - op.step_start_s(i));
  return op.t0_ns() + static_cast<std::int64_t>(std::llround(t * 1e9));
}

TEST(OperatorScript, ParsesAGoodScript) {
  const OperatorScript s = parse_operator_script(
      "rate_hz: 25\nseed: 99\nnoise_m: 0.002\ndropout: {probability: 0.1, max_frames: 4}\nlatency_s: 0.05\n"
      "stance: {p_KP_K: [0.1, -0.2, 2.5], height_m: 1.6}\nbody_id: 4\nsteps:\n"
      "  - {action: stand, duration_s: 1.0}\n"
      "  - {action: kick_left, duration_s: 0.8, amplitude_m: 0.2}\n"
      "  - {action: move_hands, duration_s: 2.0, translation_m: [0.1, 0, 0], rotation_deg: [0, 0, 10], width_m: 0.5}\n"
      "  - {action: lost, duration_s: 0.5, new_body: false}\n"
      "  - {action: low_confidence, duration_s: 0.5, confidence: 0.2}\n",
      "inline.yaml");
  EXPECT_EQ(s.name, "inline.yaml");
  EXPECT_DOUBLE_EQ(s.rate_hz, 25.0);
  EXPECT_EQ(s.seed, 99U);
  EXPECT_DOUBLE_EQ(s.noise_m, 0.002);
  EXPECT_DOUBLE_EQ(s.dropout_probability, 0.1);
  EXPECT_EQ(s.dropout_max_frames, 4);
  EXPECT_DOUBLE_EQ(s.latency_s, 0.05);
  EXPECT_EQ(s.p_KP_K, Vector3d(0.1, -0.2, 2.5));
  EXPECT_DOUBLE_EQ(s.height_m, 1.6);
  EXPECT_EQ(s.body_id, 4U);
  ASSERT_EQ(s.steps.size(), 5U);
  EXPECT_EQ(s.steps[1].action, OperatorAction::kKickLeft);
  EXPECT_DOUBLE_EQ(s.steps[1].amplitude_m, 0.2);
  EXPECT_DOUBLE_EQ(s.steps[2].hold_width_m, 0.5);
  EXPECT_EQ(s.steps[2].rotation_deg, Vector3d(0, 0, 10));
  EXPECT_FALSE(s.steps[3].new_body);
  EXPECT_DOUBLE_EQ(s.steps[4].confidence, 0.2);
  EXPECT_STREQ(to_string(s.steps[4].action), "low_confidence");
}

struct BadCase {
  std::string yaml;
  std::string field;  // must appear in the message
};

TEST(OperatorScript, EachBadFieldIsNamed) {
  const std::vector<BadCase> cases = {
      {script_text("  - {action: stand, duration_s: 1}\n", "bogus: 1\n"), "bogus: unknown key"},
      {"rate_hz: -1\nsteps:\n  - {action: stand, duration_s: 1}\n", "rate_hz: must be in"},
      {"rate_hz: fast\nsteps:\n  - {action: stand, duration_s: 1}\n", "rate_hz: expected a number"},
      {"seed: -3\nsteps:\n  - {action: stand, duration_s: 1}\n", "seed: expected a non-negative integer"},
      {"noise_m: 0.5\nsteps:\n  - {action: stand, duration_s: 1}\n", "noise_m: must be in"},
      {"dropout: {probability: 1.5}\nsteps:\n  - {action: stand, duration_s: 1}\n", "dropout.probability"},
      {"dropout: {max_frames: 0}\nsteps:\n  - {action: stand, duration_s: 1}\n", "dropout.max_frames"},
      {"stance: {height_m: 3.0}\nsteps:\n  - {action: stand, duration_s: 1}\n", "stance.height_m"},
      {"stance: {p_KP_K: [0, 1]}\nsteps:\n  - {action: stand, duration_s: 1}\n", "stance.p_KP_K: expected 3 numbers"},
      {"rate_hz: 30\n", "steps: missing field"},
      {"steps: []\n", "steps: expected a non-empty list"},
      {script_text("  - {action: stand, duration_s: 1}\n  - {action: jump, duration_s: 1}\n"),
       "steps[1].action: unknown action"},
      {script_text("  - {duration_s: 1}\n"), "steps[0].action: missing field"},
      {script_text("  - {action: stand}\n"), "steps[0].duration_s: missing field"},
      {script_text("  - {action: stand, duration_s: 0}\n"), "steps[0].duration_s: must be in"},
      {script_text("  - {action: stand, duration_s: 1}\n  - {action: hands_apart, duration_s: 1, amplitude_m: 0.3}\n"),
       "steps[1].amplitude_m: not a field of action hands_apart"},
      {script_text("  - {action: kick_left, duration_s: 1, amplitude_m: 0}\n"), "steps[0].amplitude_m: must be in"},
      {script_text("  - {action: kick_left, duration_s: 1, amplitude_m: 0.9}\n"), "steps[0].amplitude_m: must be in"},
      {script_text("  - {action: hands_apart, duration_s: 1, width_m: 2.5}\n"), "steps[0].width_m: must be in"},
      {script_text("  - {action: hands_together, duration_s: 1, gap_m: -0.1}\n"), "steps[0].gap_m: must be in"},
      {script_text("  - {action: stand, duration_s: 1}\n  - {action: move_hands, duration_s: 1, translation_m: [0, 0, "
                   "-0.6]}\n"),
       "steps[1].translation_m: the left hand leaves the operator's reach"},
      {script_text("  - {action: move_hands, duration_s: 1, translation_m: [0, x, 0]}\n"),
       "steps[0].translation_m[1]: expected a number"},
      {script_text("  - {action: low_confidence, duration_s: 1, confidence: 1.5}\n"),
       "steps[0].confidence: must be in"},
      {script_text("  - {action: lost, duration_s: 1, new_body: maybe}\n"),
       "steps[0].new_body: expected true or false"},
      {script_text("  - {action: stand, duration_s: 1, transition_s: 2}\n"), ""},  // clamped to the duration: fine
      {"steps: [\n", "YAML syntax error"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.yaml);
    if (c.field.empty()) {
      EXPECT_NO_THROW((void)parse_operator_script(c.yaml, "bad.yaml"));
      continue;
    }
    try {
      (void)parse_operator_script(c.yaml, "bad.yaml");
      ADD_FAILURE() << "no error, expected " << c.field;
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("bad.yaml: ", 0), 0U) << what;
      EXPECT_NE(what.find(c.field), std::string::npos) << what;
    }
  }
  try {
    (void)load_operator_script("/nonexistent/op.yaml");
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/op.yaml"), std::string::npos);
  }
}

TEST(OperatorScript, ShippedScriptsLoad) {
  const std::filesystem::path dir = std::filesystem::path(DUALARM_SOURCE_DIR) / "config" / "operators";
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".yaml") continue;
    names.push_back(e.path().filename().string());
    SCOPED_TRACE(e.path().string());
    OperatorScript s;
    ASSERT_NO_THROW(s = load_operator_script(e.path().string()));
    const SimulatedOperator op(s);
    EXPECT_GT(op.duration_s(), 5.0);
    EXPECT_GT(op.num_frames(), 150U);
  }
  for (const char* n : {"paper.yaml", "gestures.yaml", "near_misses.yaml", "tracking_loss.yaml"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

double dist(const SkeletonFrame& f, SkeletonJoint a, SkeletonJoint b) { return (f.p(a) - f.p(b)).norm(); }

TEST(SimulatedOperator, BodyIsPlausibleAndNothingTeleports) {
  const OperatorScript s = load_operator_script(std::string(DUALARM_SOURCE_DIR) + "/config/operators/paper.yaml");
  const SimulatedOperator op(s);
  const double H = s.height_m;
  const double floor_y = s.p_KP_K.y() - 0.530 * H;
  SkeletonFrame prev;
  bool have_prev = false;
  double max_speed = 0.0;
  for (std::int64_t t = 0; t <= static_cast<std::int64_t>(op.duration_s() * 1e9); t += 10 * kMs) {
    SkeletonFrame f;
    op.ground_truth_frame(t, f);
    // Constant segment lengths (the limbs are placed by two-link geometry).
    EXPECT_NEAR(dist(f, SkeletonJoint::kShoulderLeft, SkeletonJoint::kElbowLeft), 0.186 * H, 1e-9);
    EXPECT_NEAR(dist(f, SkeletonJoint::kElbowRight, SkeletonJoint::kWristRight), 0.146 * H, 1e-9);
    EXPECT_NEAR(dist(f, SkeletonJoint::kHipLeft, SkeletonJoint::kKneeLeft), 0.245 * H, 1e-9);
    EXPECT_NEAR(dist(f, SkeletonJoint::kKneeRight, SkeletonJoint::kAnkleRight), 0.246 * H, 1e-9);
    EXPECT_LE(dist(f, SkeletonJoint::kWristLeft, SkeletonJoint::kHandLeft), 0.045 * H + 1e-9);
    // The right ankle never leaves the floor region; the head is the highest joint.
    EXPECT_NEAR(f.p(SkeletonJoint::kAnkleRight).y() - floor_y, 0.039 * H, 0.01);
    for (const Vector3d& p : f.p_KJ_K) EXPECT_LE(p.y(), f.p(SkeletonJoint::kHead).y() + 1e-9);
    // Left and right: the operator faces the camera, so the right side has the larger x_K.
    EXPECT_GT(f.p(SkeletonJoint::kShoulderRight).x(), f.p(SkeletonJoint::kShoulderLeft).x());
    EXPECT_GT(f.p(SkeletonJoint::kHipRight).x(), f.p(SkeletonJoint::kHipLeft).x());
    if (have_prev)
      for (std::size_t j = 0; j < 16; ++j)
        max_speed = std::max(max_speed, (f.p_KJ_K[j] - prev.p_KJ_K[j]).norm() / 0.01);
    prev = f;
    have_prev = true;
  }
  EXPECT_LT(max_speed, 3.5);  // [m/s]: every change is blended (0.5 s min-jerk), nothing jumps
  EXPECT_GT(max_speed, 0.3);  // and something does move
}

TEST(SimulatedOperator, DeterministicPerSeed) {
  OperatorScript s = parse_operator_script(
      script_text("  - {action: stand, duration_s: 1}\n  - {action: kick_left, duration_s: 1}\n",
                  "dropout: {probability: 0.1, max_frames: 3}\n"),
      "x");
  s.noise_m = 0.01;
  const SimulatedOperator a(s), b(s), c(s, 8);
  EXPECT_EQ(a.seed(), 7U);
  EXPECT_EQ(c.seed(), 8U);
  int differ = 0, drops_differ = 0;
  for (std::uint32_t k = 0; k < a.num_frames(); ++k) {
    SkeletonFrame fa, fb, fc;
    bool da = false, db = false, dc = false;
    ASSERT_TRUE(a.frame_at_index(k, fa, da));
    ASSERT_TRUE(b.frame_at_index(k, fb, db));
    ASSERT_TRUE(c.frame_at_index(k, fc, dc));
    EXPECT_EQ(da, db);
    for (std::size_t j = 0; j < 16; ++j) EXPECT_EQ(fa.p_KJ_K[j], fb.p_KJ_K[j]);
    if (fa.p_KJ_K[0] != fc.p_KJ_K[0]) ++differ;
    if (da != dc) ++drops_differ;
  }
  EXPECT_EQ(differ, static_cast<int>(a.num_frames()));
  EXPECT_GT(drops_differ, 0);
  // The noise has the configured spread.
  double sum2 = 0.0;
  int n = 0;
  for (std::uint32_t k = 0; k < 30; ++k) {
    SkeletonFrame f, g;
    bool d = false;
    (void)a.frame_at_index(k, f, d);
    a.ground_truth_frame(a.capture_time_ns(k), g);
    for (std::size_t j = 0; j < 16; ++j) {
      sum2 += (f.p_KJ_K[j] - g.p_KJ_K[j]).squaredNorm();
      n += 3;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.0015);
}

TEST(SimulatedOperator, GesturePostures) {
  const OperatorScript s = parse_operator_script(
      script_text("  - {action: stand, duration_s: 1}\n"
                  "  - {action: kick_left, duration_s: 0.8, amplitude_m: 0.30}\n"
                  "  - {action: stand, duration_s: 1}\n"
                  "  - {action: hands_together, duration_s: 1.5}\n"
                  "  - {action: hands_apart, duration_s: 1.5, width_m: 1.4}\n"
                  "  - {action: kick_left, duration_s: 0.8, amplitude_m: 0.08}\n",
                  "noise_m: 0.004\n"),
      "g");
  const SimulatedOperator op(s);
  SkeletonFrame f0;
  op.ground_truth_frame(at(op, 0, 0.9), f0);
  const double ankle0 = f0.p(SkeletonJoint::kAnkleLeft).y();
  auto max_rise = [&](std::size_t step) {
    double m = -1.0;
    for (double x = 0.0; x <= 1.0; x += 0.01) {
      SkeletonFrame f;
      op.ground_truth_frame(at(op, step, x), f);
      m = std::max(m, f.p(SkeletonJoint::kAnkleLeft).y() - ankle0);
      EXPECT_NEAR(f.p(SkeletonJoint::kAnkleRight).y(), f0.p(SkeletonJoint::kAnkleRight).y(), 1e-9);  // right foot stays
    }
    return m;
  };
  EXPECT_GE(max_rise(1), 0.8 * 0.30);
  EXPECT_LE(max_rise(1), 0.30 + 1e-6);
  EXPECT_GE(max_rise(5), 0.8 * 0.08);
  EXPECT_LE(max_rise(5), 0.08 + 1e-6);
  // The delivered (noisy) frames show it too: some frame in the kick has the ankle >= 0.8 amplitude up.
  double frame_rise = -1.0;
  for (std::uint32_t k = 0; k < op.num_frames(); ++k) {
    const std::int64_t t = op.capture_time_ns(k);
    if (t < at(op, 1, 0.0) || t > at(op, 1, 1.0)) continue;
    SkeletonFrame f;
    bool d = false;
    (void)op.frame_at_index(k, f, d);
    frame_rise = std::max(frame_rise, f.p(SkeletonJoint::kAnkleLeft).y() - ankle0);
  }
  EXPECT_GE(frame_rise, 0.8 * 0.30);
  // Hands together (after the blend): < 0.1 m apart, in front of the chest; apart: > width - 0.1.
  for (double x = 0.34; x <= 1.0; x += 0.05) {  // after the 0.5 s blend of the 1.5 s steps
    const HandsTruth h = op.ground_truth_hands(at(op, 3, x));
    EXPECT_LT(h.width_m, 0.1) << x;
    EXPECT_LT(h.p_KM_K.z(), s.p_KP_K.z() - 0.2);  // in front (toward the camera)
    EXPECT_GT(h.p_KM_K.y(), s.p_KP_K.y() + 0.2);  // above the pelvis
    const HandsTruth g = op.ground_truth_hands(at(op, 4, x));
    EXPECT_GT(g.width_m, 1.4 - 0.1) << x;
    EXPECT_LT(g.width_m, 1.4 + 1e-6) << x;
  }
  // Standing: hands at the sides, below the hips... well below the shoulders.
  SkeletonFrame st;
  op.ground_truth_frame(at(op, 2, 0.9), st);
  EXPECT_LT(st.p(SkeletonJoint::kHandLeft).y(), st.p(SkeletonJoint::kHipLeft).y());
}

TEST(SimulatedOperator, MoveHandsTranslatesTheMidpointAndRotatesTheAxis) {
  const OperatorScript s = parse_operator_script(
      script_text(
          "  - {action: stand, duration_s: 1}\n"
          "  - {action: move_hands, duration_s: 1.0}\n"
          "  - {action: move_hands, duration_s: 4.0, translation_m: [0.10, 0.0, 0.05], rotation_deg: [0, 0, 20]}\n"
          "  - {action: hold, duration_s: 1.0}\n"
          "  - {action: move_hands, duration_s: 2.0, rotation_deg: [0, -30, 0]}\n"
          "  - {action: walk, duration_s: 2.0, translation_m: [0.5, 0, 0]}\n"),
      "m");
  const SimulatedOperator op(s);
  const HandsTruth h0 = op.ground_truth_hands(at(op, 2, 0.0));
  EXPECT_NEAR(h0.width_m, 0.4, 1e-9);  // the default holding posture
  EXPECT_NEAR((h0.axis_K - Vector3d::UnitX()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(h0.p_KM_K.z(), s.p_KP_K.z() - 0.35, 1e-9);  // 0.35 m in front
  const HandsTruth h1 = op.ground_truth_hands(at(op, 3, 0.0));
  EXPECT_NEAR((h1.p_KM_K - h0.p_KM_K - Vector3d(0.10, 0.0, 0.05)).norm(), 0.0, 1e-9);
  const Vector3d axis1 = Eigen::AngleAxisd(20.0 * std::numbers::pi / 180.0, Vector3d::UnitZ()) * h0.axis_K;
  EXPECT_NEAR((h1.axis_K - axis1).norm(), 0.0, 1e-9);
  EXPECT_NEAR(h1.width_m, 0.4, 1e-9);  // rigid
  // Smooth (min-jerk): halfway through the step, half of the translation.
  const HandsTruth hm = op.ground_truth_hands(at(op, 2, 0.5));
  EXPECT_NEAR((hm.p_KM_K - h0.p_KM_K - Vector3d(0.05, 0.0, 0.025)).norm(), 0.0, 1e-9);
  // Held, then a rotation about the vertical composes with the previous one.
  const HandsTruth h2 = op.ground_truth_hands(at(op, 3, 1.0));
  EXPECT_NEAR((h2.p_KM_K - h1.p_KM_K).norm(), 0.0, 1e-12);
  const HandsTruth h3 = op.ground_truth_hands(at(op, 5, 0.0));
  const Vector3d axis3 = Eigen::AngleAxisd(-30.0 * std::numbers::pi / 180.0, Vector3d::UnitY()) * axis1;
  EXPECT_NEAR((h3.axis_K - axis3).norm(), 0.0, 1e-9);
  EXPECT_NEAR((h3.p_KM_K - h1.p_KM_K).norm(), 0.0, 1e-9);
  // Walking carries the whole body, hands included.
  const HandsTruth h4 = op.ground_truth_hands(at(op, 5, 1.0));
  EXPECT_NEAR((h4.p_KM_K - h3.p_KM_K - Vector3d(0.5, 0, 0)).norm(), 0.0, 1e-9);
}

TEST(SimulatedOperator, LockstepReadDropoutsLossAndBodyIds) {
  const OperatorScript s = parse_operator_script(
      script_text("  - {action: stand, duration_s: 2}\n"
                  "  - {action: lost, duration_s: 1.0}\n"
                  "  - {action: low_confidence, duration_s: 1.0}\n"
                  "  - {action: lost, duration_s: 0.2, new_body: false}\n"
                  "  - {action: stand, duration_s: 1.0}\n",
                  "dropout: {probability: 0.2, max_frames: 3}\nbody_id: 5\n"),
      "d");
  const std::int64_t t0 = 1'000 * kMs;
  SimulatedOperator op(s, std::nullopt, t0);
  SkeletonFrame f;
  EXPECT_EQ(op.read(f), LinkStatus::kNoData);  // before frame 0 is available (latency 40 ms)
  op.advance_to(t0 + 39 * kMs);
  EXPECT_EQ(op.read(f), LinkStatus::kNoData);
  // Walk the whole script in 2 ms steps (a 500 Hz cycle): every delivered frame is seen once,
  // in order, never a dropped one, never early.
  std::vector<std::uint32_t> seen;
  std::map<LinkStatus, int> statuses;
  bool lost_in_first_loss = false, ok_after = false;
  const std::int64_t t_end = t0 + static_cast<std::int64_t>((op.duration_s() + 0.5) * 1e9);
  for (std::int64_t t = t0; t <= t_end; t += 2 * kMs) {
    op.advance_to(t);
    const LinkStatus st = op.read(f);
    ++statuses[st];
    if (st == LinkStatus::kOk) {
      EXPECT_LE(f.t_capture_ns + 40 * kMs, t);                  // never before capture + latency
      EXPECT_LT(t - (f.t_capture_ns + 40 * kMs), 2 * kMs + 1);  // and at the first read after it
      bool dropped = true;
      SkeletonFrame g;
      (void)op.frame_at_index(f.sequence, g, dropped);
      EXPECT_FALSE(dropped) << f.sequence;
      EXPECT_EQ(g.p_KJ_K[3], f.p_KJ_K[3]);
      if (!seen.empty()) {
        EXPECT_GT(f.sequence, seen.back());
      }
      seen.push_back(f.sequence);
      const double ts = static_cast<double>(f.t_capture_ns - t0) * 1e-9;
      EXPECT_FALSE(ts >= 2.0 && ts < 3.0) << "a frame in the lost step";
      EXPECT_EQ(f.body_id, ts < 2.0 ? 5U : 6U);  // a new body after the first loss, not the second
      EXPECT_DOUBLE_EQ(f.confidence[0], ts >= 3.0 && ts < 4.0 ? 0.1 : 1.0);
      if (lost_in_first_loss && ts >= 3.0) ok_after = true;
    }
    const double tn = static_cast<double>(t - t0) * 1e-9;
    if (st == LinkStatus::kLost) {
      EXPECT_GT(tn, 2.0 + 0.5 - 0.15);  // only after 500 ms without frames (the last may be a dropout before)
      EXPECT_LT(tn, 3.0 + 0.04 + 0.1);
      lost_in_first_loss = true;
    }
  }
  EXPECT_TRUE(lost_in_first_loss);
  EXPECT_TRUE(ok_after);
  EXPECT_GT(statuses[LinkStatus::kNoData], 0);
  // The dropouts drop about p / (1 - p + p * mean_run) ... at least some, and not most.
  std::uint32_t delivered_in_script = 0, dropped_visible = 0;
  for (std::uint32_t k = 0; k < op.num_frames(); ++k) {
    bool d = false;
    (void)op.frame_at_index(k, f, d);
    const double ts = static_cast<double>(k) / 30.0;
    const bool in_lost = (ts >= 2.0 && ts < 3.0) || (ts >= 4.0 && ts < 4.2);
    if (in_lost) {
      EXPECT_TRUE(d) << k;
    }
    if (!in_lost && d) ++dropped_visible;
    if (!d) ++delivered_in_script;
  }
  EXPECT_GT(dropped_visible, 10U);
  EXPECT_LT(dropped_visible, op.num_frames() / 2);
  // Every delivered frame of the script was read exactly once (a 2 ms cycle never misses a 30 Hz frame).
  const auto seen_in_script = std::count_if(seen.begin(), seen.end(),
                                            [&](std::uint32_t k) { return k < op.num_frames(); });
  EXPECT_EQ(static_cast<std::uint32_t>(seen_in_script), delivered_in_script);
  // Past the end the operator keeps standing: frames keep coming.
  EXPECT_GT(seen.back(), op.num_frames());
}

TEST(SimulatedOperator, RecordingReplaysBitIdentical) {
  OperatorScript s = load_operator_script(std::string(DUALARM_SOURCE_DIR) + "/config/operators/tracking_loss.yaml");
  const std::int64_t t0 = 5'000 * kMs;
  SimulatedOperator live(s, 42, t0);
  const std::string path = (std::filesystem::temp_directory_path() / "dualarm_test_skeleton_recording.csv").string();
  write_skeleton_recording(path, live.record());
  SkeletonRecording rec = load_skeleton_recording(path);
  std::filesystem::remove(path);
  EXPECT_EQ(rec.start_ns, t0);
  EXPECT_GT(rec.frames.size(), 300U);
  ReplayedOperator replay(std::move(rec));
  int ok = 0, lost = 0;
  const std::int64_t t_end = t0 + static_cast<std::int64_t>(live.duration_s() * 1e9);
  for (std::int64_t t = t0; t < t_end; t += 2 * kMs) {
    live.advance_to(t);
    replay.advance_to(t);
    SkeletonFrame a, b;
    const LinkStatus sa = live.read(a);
    const LinkStatus sb = replay.read(b);
    ASSERT_EQ(sa, sb) << t;
    if (sa != LinkStatus::kOk) {
      lost += sa == LinkStatus::kLost ? 1 : 0;
      continue;
    }
    ++ok;
    ASSERT_EQ(a.t_capture_ns, b.t_capture_ns);
    ASSERT_EQ(a.sequence, b.sequence);
    ASSERT_EQ(a.body_id, b.body_id);
    for (std::size_t j = 0; j < 16; ++j) {
      ASSERT_EQ(std::memcmp(a.p_KJ_K[j].data(), b.p_KJ_K[j].data(), 3 * sizeof(double)), 0) << j;
      ASSERT_EQ(a.confidence[j], b.confidence[j]);
    }
  }
  EXPECT_GT(ok, 300);
  EXPECT_GT(lost, 0);  // the script's 1.5 s loss
  EXPECT_THROW((void)load_skeleton_recording("/nonexistent.csv"), std::runtime_error);
}

TEST(SkeletonStreamServer, EndToEndThroughTheDriverInEveryLayout) {
  const OperatorScript s = parse_operator_script(
      script_text("  - {action: stand, duration_s: 0.3}\n  - {action: move_hands, duration_s: 0.5}\n",
                  "noise_m: 0.003\n"),
      "e");
  for (const drivers::SkeletonJointSet set :
       {drivers::SkeletonJointSet::kCanonical, drivers::SkeletonJointSet::kKinectV2,
        drivers::SkeletonJointSet::kAzureKinect, drivers::SkeletonJointSet::kMediaPipePose,
        drivers::SkeletonJointSet::kOpenNiNite}) {
    SCOPED_TRACE(drivers::to_string(set));
    const std::int64_t t0 = drivers::monotonic_ns();
    const SimulatedOperator op(s, std::nullopt, t0);
    drivers::SkeletonLinkConfig lc;
    lc.local = {0x7F000001U, 0};
    drivers::UdpSkeletonSource link(lc);
    SkeletonServerConfig sc;
    sc.destination = link.local();
    sc.joint_set = set;
    sc.sender_clock_offset_ns = 3'000'000'000;  // the tracker's clock differs from ours
    SkeletonStreamServer server(op, sc);
    int ok = 0;
    const std::int64_t t_end = t0 + 800 * kMs;
    while (drivers::monotonic_ns() < t_end) {
      (void)server.poll(drivers::monotonic_ns());
      (void)::poll(nullptr, 0, 2);
      SkeletonFrame f;
      if (link.read(f) != LinkStatus::kOk) continue;
      ++ok;
      SkeletonFrame want;
      bool dropped = false;
      (void)op.frame_at_index(f.sequence, want, dropped);
      EXPECT_FALSE(dropped);
      EXPECT_NEAR(static_cast<double>(f.t_capture_ns - want.t_capture_ns), 0.0, 20e6);  // back on our clock
      for (std::size_t j = 0; j < 16; ++j) {
        const auto joint = static_cast<SkeletonJoint>(j);
        Vector3d p = want.p_KJ_K[j];
        if (set == drivers::SkeletonJointSet::kMediaPipePose && joint == SkeletonJoint::kNeck)
          p = 0.5 * (want.p(SkeletonJoint::kShoulderLeft) + want.p(SkeletonJoint::kShoulderRight));
        if (set == drivers::SkeletonJointSet::kOpenNiNite && joint == SkeletonJoint::kWristLeft)
          p = want.p(SkeletonJoint::kHandLeft);
        if (set == drivers::SkeletonJointSet::kOpenNiNite && joint == SkeletonJoint::kWristRight)
          p = want.p(SkeletonJoint::kHandRight);
        EXPECT_NEAR((f.p_KJ_K[j] - p).norm(), 0.0, 1e-6) << control::skeleton_joint_name(joint);
      }
    }
    EXPECT_GT(ok, 15);                     // ~24 frames in 0.8 s at 30 Hz
    EXPECT_LT(link.counters().stale, 3U);  // a poll more than ~110 ms late (a loaded machine) makes one stale
    EXPECT_EQ(link.counters().malformed_total, 0U);
    EXPECT_GT(server.sent(), 20U);
  }
}

}  // namespace
}  // namespace dualarm::hostsim
