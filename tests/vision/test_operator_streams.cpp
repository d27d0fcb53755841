// Gestures from the shipped operator scripts (config/operators/), streamed by the simulated
// operator at 30 Hz with noise and dropouts: each gesture once from gestures.yaml, none from
// near_misses.yaml, and tracking loss in tracking_loss.yaml detected without a gesture being made
// of it. This is the recogniser as the operator thread runs it (OperatorPipeline::process).
#include <dualarm/hostsim/simulated_operator.hpp>
#include <dualarm/vision/operator_pipeline.hpp>

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace dualarm::vision {
namespace {

using control::OperatorEvent;

struct Outcome {
  std::vector<std::pair<double, OperatorEvent>> events;
  std::uint32_t losses = 0;
  std::uint32_t regains = 0;
};

// Streams a script through the pipeline's processing in lockstep (2 ms steps, ticks between frames).
Outcome stream(const std::string& file, double extra_s = 1.0) {
  hostsim::SimulatedOperator op(
      hostsim::load_operator_script(std::string(DUALARM_SOURCE_DIR) + "/config/operators/" + file));
  OperatorPipeline pipe;
  Outcome out;
  control::SkeletonFrame f;
  bool tracked = false;
  const auto note = [&](const OperatorCommand& c) {
    if (c.event != OperatorEvent::kNone) out.events.emplace_back(static_cast<double>(c.t_ns) * 1e-9, c.event);
    if (tracked && !c.tracked) ++out.losses;
    if (!tracked && c.tracked) ++out.regains;
    tracked = c.tracked;
  };
  const auto end_ns = static_cast<std::int64_t>((op.duration_s() + extra_s) * 1e9);
  for (std::int64_t t = 0; t <= end_ns; t += 2'000'000) {
    op.advance_to(t);
    if (op.read(f) == control::LinkStatus::kOk) {
      note(pipe.process(f));
    } else if (t % 34'000'000 == 0) {
      OperatorCommand c;
      if (pipe.process_tick(t, c)) note(c);
    }
  }
  return out;
}

TEST(OperatorStreams, EachGestureOnceFromTheGestureScript) {
  const Outcome o = stream("gestures.yaml");
  ASSERT_EQ(o.events.size(), 3u);
  EXPECT_EQ(o.events[0].second, OperatorEvent::kKick);
  EXPECT_EQ(o.events[1].second, OperatorEvent::kHandsTogether);
  EXPECT_EQ(o.events[2].second, OperatorEvent::kHandsApart);
  // In the script's order and within its steps: kick in [2, 2.8] s, together in [4.8, 6.3], apart in [8.3, 9.8].
  EXPECT_GT(o.events[0].first, 2.0);
  EXPECT_LT(o.events[0].first, 2.9);
  EXPECT_GT(o.events[1].first, 4.8);
  EXPECT_LT(o.events[1].first, 6.4);
  EXPECT_GT(o.events[2].first, 8.3);
  EXPECT_LT(o.events[2].first, 9.9);
  EXPECT_EQ(o.losses, 0u);
}

TEST(OperatorStreams, NoGestureFromTheNearMisses) {
  const Outcome o = stream("near_misses.yaml");
  for (const auto& [t, e] : o.events) ADD_FAILURE() << to_string(e) << " recognised at " << t << " s";
  EXPECT_TRUE(o.events.empty());
}

TEST(OperatorStreams, TrackingLossIsSeenAndMakesNoGesture) {
  const Outcome o = stream("tracking_loss.yaml");
  // The 1.5 s walk-out (then low confidence) is a loss; the 0.3 s occlusion lasts the recogniser's
  // lost_timeout_s plus up to one frame, so it may count as a second one.
  EXPECT_GE(o.losses, 1u);
  EXPECT_LE(o.losses, 2u);
  EXPECT_EQ(o.regains, o.losses + 1);  // the first sight, and one per loss
  // The kick at the start and the hands apart at the end are the only gestures.
  ASSERT_EQ(o.events.size(), 2u);
  EXPECT_EQ(o.events.front().second, OperatorEvent::kKick);
  EXPECT_EQ(o.events.back().second, OperatorEvent::kHandsApart);
}

TEST(OperatorStreams, ThePaperSessionGivesItsGestures) {
  const Outcome o = stream("paper.yaml");
  ASSERT_FALSE(o.events.empty());
  EXPECT_EQ(o.events.front().second, OperatorEvent::kKick);  // the start
  bool pause = false;
  for (const auto& [t, e] : o.events) pause = pause || e == OperatorEvent::kHandsTogether;
  EXPECT_TRUE(pause);
  EXPECT_EQ(o.losses, 0u);
}

}  // namespace
}  // namespace dualarm::vision
