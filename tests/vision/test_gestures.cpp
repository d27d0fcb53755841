// Gestures, the hands pose and its filter, and the teleoperation mapping, on a synthetic stick
// figure (the simulated operator's scripted streams are tested in test_operator_streams.cpp).
#include <dualarm/vision/gestures.hpp>
#include <dualarm/vision/operator_pipeline.hpp>
#include <dualarm/vision/teleop.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

namespace dualarm::vision {
namespace {

using control::OperatorEvent;
using control::SkeletonFrame;
using control::Vector3d;
using J = control::SkeletonJoint;

constexpr double kFrameS = 1.0 / 30.0;

// A person 1.75 m tall facing the tracker 2.4 m away (pelvis at the origin of the figure); their
// left at +x_K, up +y_K, the tracker at -z_K.
struct Figure {
  Vector3d pelvis{0.0, 0.0, 2.4};
  Vector3d hand_l{0.20, 0.25, -0.35}, hand_r{-0.20, 0.25, -0.35};  // holding posture, from the pelvis
  Vector3d ankle_l{0.10, -0.90, 0.0}, ankle_r{-0.10, -0.90, 0.0};
  double confidence = 0.9;
  SkeletonFrame frame(double t_s, std::uint32_t seq) const {
    SkeletonFrame f;
    auto set = [&](J j, const Vector3d& offset) {
      f.p_KJ_K[static_cast<std::size_t>(j)] = pelvis + offset;
      f.confidence[static_cast<std::size_t>(j)] = confidence;
    };
    set(J::kHead, {0.0, 0.70, 0.0});
    set(J::kNeck, {0.0, 0.52, 0.0});
    set(J::kShoulderLeft, {0.19, 0.47, 0.0});
    set(J::kShoulderRight, {-0.19, 0.47, 0.0});
    set(J::kElbowLeft, {0.22, 0.22, -0.10});
    set(J::kElbowRight, {-0.22, 0.22, -0.10});
    set(J::kWristLeft, hand_l - Vector3d(0.0, 0.0, -0.05));
    set(J::kWristRight, hand_r - Vector3d(0.0, 0.0, -0.05));
    set(J::kHandLeft, hand_l);
    set(J::kHandRight, hand_r);
    set(J::kHipLeft, {0.10, 0.0, 0.0});
    set(J::kHipRight, {-0.10, 0.0, 0.0});
    set(J::kKneeLeft, 0.5 * ankle_l + Vector3d(0.05, 0.0, 0.0));
    set(J::kKneeRight, 0.5 * ankle_r - Vector3d(0.05, 0.0, 0.0));
    set(J::kAnkleLeft, ankle_l);
    set(J::kAnkleRight, ankle_r);
    f.t_capture_ns = static_cast<std::int64_t>(std::llround(t_s * 1e9));
    f.sequence = seq;
    return f;
  }
};

// Feeds `seconds` of frames to `r`, with `pose(t_into_segment, figure)` shaping the figure;
// returns the events recognised.
struct Stream {
  GestureRecognizer r;
  double t = 0.0;
  std::uint32_t seq = 0;
  std::vector<std::pair<double, OperatorEvent>> events;
  void run(double seconds, const std::function<void(double, Figure&)>& pose) {
    const double t0 = t;
    while (t < t0 + seconds - 1e-9) {
      Figure fig;
      pose(t - t0, fig);
      const GestureUpdate u = r.update(fig.frame(t, ++seq));
      if (u.event != OperatorEvent::kNone) events.emplace_back(t, u.event);
      t += kFrameS;
    }
  }
  void stand(double seconds) {
    run(seconds, [](double, Figure&) {});
  }
};

void kick(Figure& f, double amplitude, double phase) {  // phase in [0, 1]: out and back
  const double s = std::sin(3.14159265358979 * phase);
  f.ankle_l += amplitude * s * Vector3d(0.0, 0.6, -0.8);
}

TEST(Gestures, LeftKickIsRecognisedOnceAndSmallOrRightKicksAreNot) {
  Stream s;
  s.stand(1.0);
  s.run(0.8, [](double t, Figure& f) { kick(f, 0.35, t / 0.8); });
  s.stand(2.0);
  ASSERT_EQ(s.events.size(), 1u);
  EXPECT_EQ(s.events[0].second, OperatorEvent::kKick);
  EXPECT_GT(s.events[0].first, 1.1);  // after the dwell, during the kick
  EXPECT_LT(s.events[0].first, 1.8);

  Stream small;
  small.stand(1.0);
  small.run(0.8, [](double t, Figure& f) { kick(f, 0.08, t / 0.8); });
  small.stand(1.0);
  EXPECT_TRUE(small.events.empty());

  Stream right;
  right.stand(1.0);
  right.run(0.8, [](double t, Figure& f) {
    f.ankle_r += 0.35 * std::sin(3.14159265358979 * t / 0.8) * Vector3d(0.0, 0.6, -0.8);
  });
  right.stand(1.0);
  EXPECT_TRUE(right.events.empty());
}

TEST(Gestures, HandsTogetherNeedsItsDwell) {
  const auto together = [](double, Figure& f) {
    f.hand_l = {0.03, 0.30, -0.30};
    f.hand_r = {-0.03, 0.30, -0.30};
  };
  Stream s;
  s.stand(1.0);
  s.run(1.2, together);
  s.stand(1.0);
  ASSERT_EQ(s.events.size(), 1u);
  EXPECT_EQ(s.events[0].second, OperatorEvent::kHandsTogether);
  EXPECT_NEAR(s.events[0].first, 1.0 + 0.5, 2.0 * kFrameS);

  Stream brief;  // a clap, not a pause
  brief.stand(1.0);
  brief.run(0.3, together);
  brief.stand(1.0);
  EXPECT_TRUE(brief.events.empty());
}

TEST(Gestures, HandsApartScalesWithTheOperatorAndIgnoresAModestSpread) {
  const auto apart = [](double width) {
    return [width](double, Figure& f) {
      f.hand_l = {0.5 * width, 0.45, 0.0};
      f.hand_r = {-0.5 * width, 0.45, 0.0};
    };
  };
  Stream s;
  s.stand(1.0);
  s.run(1.2, apart(1.5));
  s.stand(1.0);
  ASSERT_EQ(s.events.size(), 1u);
  EXPECT_EQ(s.events[0].second, OperatorEvent::kHandsApart);

  Stream modest;
  modest.stand(1.0);
  modest.run(1.5, apart(0.9));  // 0.9 m < 2.8 x 0.38 m
  modest.stand(1.0);
  EXPECT_TRUE(modest.events.empty());
}

TEST(Gestures, HoldingAndMovingTheHandsIsNoGesture) {
  Stream s;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.005);
  s.run(20.0, [&](double t, Figure& f) {
    const Vector3d d(0.15 * std::sin(0.7 * t), 0.10 * std::sin(0.5 * t), 0.12 * std::cos(0.3 * t));
    const double yaw = 0.4 * std::sin(0.4 * t);
    const Vector3d half(0.2 * std::cos(yaw), 0.0, 0.2 * std::sin(yaw));
    f.hand_l = Vector3d(0.0, 0.25, -0.35) + d + half + Vector3d(noise(rng), noise(rng), noise(rng));
    f.hand_r = Vector3d(0.0, 0.25, -0.35) + d - half + Vector3d(noise(rng), noise(rng), noise(rng));
  });
  EXPECT_TRUE(s.events.empty());
  EXPECT_TRUE(s.r.tracked());
}

TEST(Gestures, RefractoryPeriodAndRearming) {
  const auto together = [](double, Figure& f) {
    f.hand_l = {0.03, 0.30, -0.30};
    f.hand_r = {-0.03, 0.30, -0.30};
  };
  Stream held;
  held.stand(1.0);
  held.run(2.0, together);  // held: fires once, never twice without clearing
  EXPECT_EQ(held.events.size(), 1u);

  Stream s;
  s.stand(1.0);
  s.run(0.7, together);  // fires at 1.5 s
  s.stand(0.1);          // cleared, but the kick comes within 1.5 s of the first gesture
  s.run(1.0, [](double t, Figure& f) { kick(f, 0.35, t / 1.0); });
  EXPECT_EQ(s.events.size(), 1u);
  EXPECT_EQ(s.r.counters().refractory_suppressed, 1u);
  s.stand(1.5);
  s.run(1.0, together);  // cleared and past the refractory period
  ASSERT_EQ(s.events.size(), 2u);
  EXPECT_EQ(s.events[1].second, OperatorEvent::kHandsTogether);
}

TEST(Gestures, TrackingLossIsDetectedAndNoGestureCompletesAcrossIt) {
  Stream s;
  s.stand(1.0);
  EXPECT_TRUE(s.r.tracked());
  // Frames stop: lost after lost_timeout_s.
  const double t_last = s.t - kFrameS;
  GestureUpdate u = s.r.tick(static_cast<std::int64_t>((t_last + 0.25) * 1e9));
  EXPECT_TRUE(u.tracked);
  u = s.r.tick(static_cast<std::int64_t>((t_last + 0.35) * 1e9));
  EXPECT_FALSE(u.tracked);
  EXPECT_TRUE(u.tracking_changed);
  s.t += 0.4;
  // Low-confidence frames keep it lost; hands together seen only at low confidence never fires.
  s.run(1.0, [](double, Figure& f) {
    f.confidence = 0.1;
    f.hand_l = {0.03, 0.30, -0.30};
    f.hand_r = {-0.03, 0.30, -0.30};
  });
  EXPECT_FALSE(s.r.tracked());
  // Back with the hands already together: not armed until they were seen apart.
  s.run(1.0, [](double, Figure& f) {
    f.hand_l = {0.03, 0.30, -0.30};
    f.hand_r = {-0.03, 0.30, -0.30};
  });
  EXPECT_TRUE(s.r.tracked());
  EXPECT_TRUE(s.events.empty());
  EXPECT_EQ(s.r.counters().tracking_losses, 1u);
}

TEST(HandsFilter, OneEuroSmoothsStillHandsAndFollowsMotion) {
  OneEuroFilter<3> f(1.0, 2.0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  double raw_var = 0.0, out_var = 0.0;
  const int n = 600;
  for (int i = 0; i < n; ++i) {
    const Vector3d x(noise(rng), noise(rng), noise(rng));
    const Vector3d y = f.filter(x, i * kFrameS);
    if (i > 30) {
      raw_var += x.squaredNorm();
      out_var += y.squaredNorm();
    }
  }
  EXPECT_LT(out_var, 0.25 * raw_var);  // at 30 Hz with a 1 Hz cut-off: well under a quarter
  // A 0.2 m/s ramp: the filtered value follows within a few centimetres.
  OneEuroFilter<3> g(1.0, 2.0);
  double lag = 0.0;
  for (int i = 0; i < 90; ++i) {
    const Vector3d x(0.2 * i * kFrameS, 0.0, 0.0);
    lag = (x - g.filter(x, i * kFrameS)).norm();
  }
  EXPECT_LT(lag, 0.03);
}

TEST(HandsPose, FrameFromTheHands) {
  Figure fig;
  const HandsPose h = hands_pose(fig.frame(0.0, 1), 0.5);
  ASSERT_TRUE(h.valid);
  EXPECT_TRUE((h.p_KH_K - (fig.pelvis + Vector3d(0.0, 0.25, -0.35))).norm() < 1e-12);
  EXPECT_NEAR((h.R_KH.transpose() * h.R_KH - control::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(h.R_KH.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(h.R_KH.col(0).dot(Vector3d(-1.0, 0.0, 0.0)), 1.0, 1e-12);  // left hand -> right hand
  fig.confidence = 0.2;
  EXPECT_FALSE(hands_pose(fig.frame(0.0, 2), 0.5).valid);
}

HandsPose hands_at(const Vector3d& mid, double yaw_rad) {
  HandsPose h;
  h.valid = true;
  h.p_KH_K = mid;
  h.R_KH = Eigen::AngleAxisd(yaw_rad, Vector3d::UnitY()).toRotationMatrix();
  return h;
}

TEST(Teleop, MovesTheObjectByTheHandsChangeInTheRobotFrame) {
  TeleopParams p;
  TeleopMapper m(p);
  control::Transform X0;
  X0.p = {0.6, 0.0, 0.9};
  const HandsPose h0 = hands_at({0.0, 1.2, 2.0}, 0.0);
  // Not engaged: holds whatever it was given.
  m.release(X0);
  EXPECT_TRUE((m.step(hands_at({0.3, 1.2, 2.0}, 0.0), 0.002).p - X0.p).norm() < 1e-12);
  m.clutch(X0, h0);
  // Hands 0.1 m along x_K -> object 0.1 m along R_BK x_K = y_B, after the rate limit lets it.
  const HandsPose h1 = hands_at({0.1, 1.2, 2.0}, 0.0);
  const double dt = 0.002;
  double max_step = 0.0;
  control::Vector3d prev = X0.p;
  for (int i = 0; i < 1000; ++i) {
    const control::Transform& X = m.step(h1, dt);
    max_step = std::max(max_step, (X.p - prev).norm());
    prev = X.p;
  }
  EXPECT_LE(max_step, p.max_speed_m_s * dt + 1e-12);
  EXPECT_TRUE((m.command().p - (X0.p + Vector3d(0.0, 0.1, 0.0))).norm() < 1e-9);
  // A turn of the hands about the vertical (y_K) turns the object about z_B, at the rate limit.
  const HandsPose h2 = hands_at({0.1, 1.2, 2.0}, 0.3);
  control::Matrix3d R_prev = m.command().R;
  double max_rot = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const control::Transform& X = m.step(h2, dt);
    max_rot = std::max(max_rot, Eigen::AngleAxisd(control::Matrix3d(X.R * R_prev.transpose())).angle());
    R_prev = X.R;
  }
  EXPECT_LE(max_rot, p.max_rate_rad_s * dt + 1e-9);
  const Eigen::AngleAxisd turned(control::Matrix3d(m.command().R * X0.R.transpose()));
  EXPECT_NEAR(turned.angle(), 0.3, 1e-6);
  EXPECT_NEAR(std::abs(turned.axis().dot(Vector3d::UnitZ())), 1.0, 1e-6);
}

TEST(Teleop, WorkspaceAndRotationAreClamped) {
  TeleopParams p;
  TeleopMapper m(p);
  control::Transform X0;
  X0.p = {0.6, 0.0, 0.9};
  m.clutch(X0, hands_at({0.0, 1.2, 2.0}, 0.0));
  // Hands 1 m up and 1 m sideways, turned 1.5 rad: the goal stays in the box and within the cone.
  const control::Transform G = m.goal(hands_at({1.0, 2.2, 2.0}, 1.5));
  const Vector3d d = G.p - X0.p;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(d[i], p.box_max_m[i] + 1e-12);
    EXPECT_GE(d[i], p.box_min_m[i] - 1e-12);
  }
  EXPECT_NEAR(d.y(), p.box_max_m.y(), 1e-12);
  EXPECT_NEAR(d.z(), p.box_max_m.z(), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(control::Matrix3d(G.R * X0.R.transpose())).angle(), p.max_rotation_rad, 1e-9);
  // Invalid hands: the goal is the current command.
  HandsPose bad;
  EXPECT_TRUE((m.goal(bad).p - m.command().p).norm() < 1e-12);
}

TEST(OperatorPipeline, SubmittedFramesComeOutInOrderWithTheirGestures) {
  OperatorPipeline pipe;
  pipe.start();
  Figure fig;
  std::uint32_t seq = 0;
  double t = 0.0;
  std::vector<OperatorCommand> got;
  const auto feed = [&](const Figure& f) {
    ASSERT_TRUE(pipe.submit(f.frame(t, ++seq)));
    t += kFrameS;
    while (pipe.processed() < seq) std::this_thread::yield();
    OperatorCommand c;
    while (pipe.commands().try_pop(c)) got.push_back(c);
  };
  for (int i = 0; i < 30; ++i) feed(fig);
  Figure together;
  together.hand_l = {0.03, 0.30, -0.30};
  together.hand_r = {-0.03, 0.30, -0.30};
  for (int i = 0; i < 30; ++i) feed(together);
  pipe.stop();
  ASSERT_EQ(got.size(), 60u);
  int events = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].sequence, i + 1);
    EXPECT_TRUE(got[i].tracked);
    if (got[i].event == OperatorEvent::kHandsTogether) ++events;
  }
  EXPECT_EQ(events, 1);
  EXPECT_TRUE(got.front().hands.valid);
}

}  // namespace
}  // namespace dualarm::vision
