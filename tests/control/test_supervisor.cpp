// The Fig. 11 supervisor: every transition of the table, every loop break and its reaction, the
// gestures that mean nothing in a state, tracking loss, timeouts, time accounting.
#include <dualarm/control/supervisor.hpp>

#include <gtest/gtest.h>

#include <vector>

namespace dualarm::control {
namespace {

using MS = MissionState;
using OE = OperatorEvent;

// Drives a supervisor cycle by cycle (2 ms) with one input mutated per call.
struct Driver {
  Supervisor sup;
  double t = 0.0;
  SupervisorOutput step(SupervisorInput in = {}) {
    in.t_s = t;
    t += 0.002;
    return sup.step(in);
  }
  SupervisorOutput event(OE e) {
    SupervisorInput in;
    in.event = e;
    return step(in);
  }
};

// Takes a fresh supervisor to `target` through the normal path.
void drive_to(Driver& d, MS target) {
  const std::vector<MS> path = {MS::kLocate, MS::kApproach, MS::kSqueeze, MS::kLift, MS::kHome, MS::kReady};
  d.step();
  for (std::size_t i = 1; i < path.size() && d.sup.state() != target; ++i) {
    SupervisorInput in;
    switch (d.sup.state()) {
      case MS::kLocate: in.aligned = true; break;
      case MS::kApproach: in.in_contact = true; break;
      case MS::kSqueeze: in.squeeze_settled = true; break;
      case MS::kLift: in.lifted = true; break;
      case MS::kHome: in.at_target = true; break;
      default: break;
    }
    const SupervisorOutput out = d.step(in);
    ASSERT_TRUE(out.changed);
    ASSERT_EQ(out.state, path[i]);
  }
  if (target == MS::kTeleop) d.event(OE::kKick);
  if (target == MS::kPause) {
    d.event(OE::kKick);
    d.event(OE::kHandsTogether);
  }
  if (target == MS::kRelease) d.event(OE::kHandsApart);
  if (target == MS::kReleased) {
    d.event(OE::kHandsApart);
    SupervisorInput in;
    in.at_target = true;
    d.step(in);
  }
  ASSERT_EQ(d.sup.state(), target);
}

TEST(Supervisor, NormalPathFollowsFig11) {
  Driver d;
  EXPECT_EQ(d.step().state, MS::kLocate);
  // Nothing moves a state without its condition.
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(d.step().changed);
  drive_to(d, MS::kReady);
  EXPECT_EQ(d.sup.transitions(), 5u);
  EXPECT_EQ(d.sup.cause(), BreakCause::kNone);
  EXPECT_FALSE(d.sup.finished());
}

TEST(Supervisor, GestureTableDependsOnTheState) {
  struct Row {
    MS from;
    OE event;
    MS to;
  };
  const std::vector<Row> table = {
      {MS::kReady, OE::kKick, MS::kTeleop},
      {MS::kReady, OE::kHandsApart, MS::kRelease},
      {MS::kReady, OE::kHandsTogether, MS::kReady},
      {MS::kTeleop, OE::kHandsTogether, MS::kPause},
      {MS::kTeleop, OE::kHandsApart, MS::kHome},
      {MS::kTeleop, OE::kKick, MS::kTeleop},
      {MS::kPause, OE::kKick, MS::kTeleop},
      {MS::kPause, OE::kHandsApart, MS::kHome},
      {MS::kPause, OE::kHandsTogether, MS::kPause},
      {MS::kReleased, OE::kKick, MS::kExit},
      {MS::kReleased, OE::kHandsApart, MS::kReleased},
      {MS::kReleased, OE::kHandsTogether, MS::kReleased},
  };
  for (const Row& r : table) {
    Driver d;
    drive_to(d, r.from);
    const std::uint32_t ignored = d.sup.ignored_events();
    const SupervisorOutput out = d.event(r.event);
    EXPECT_EQ(out.state, r.to) << to_string(r.from) << " + " << to_string(r.event);
    EXPECT_EQ(Supervisor::on_event(r.from, r.event), r.to);
    if (r.to == r.from) {
      EXPECT_FALSE(out.changed);
      EXPECT_EQ(d.sup.ignored_events(), ignored + 1);
    } else {
      EXPECT_EQ(out.accepted, r.event);
      EXPECT_EQ(out.previous, r.from);
    }
  }
  // Gestures mean nothing while the robot works on its own.
  for (MS s : {MS::kLocate, MS::kApproach, MS::kSqueeze, MS::kLift, MS::kHome, MS::kRelease})
    for (OE e : {OE::kKick, OE::kHandsTogether, OE::kHandsApart}) EXPECT_EQ(Supervisor::on_event(s, e), s);
}

TEST(Supervisor, FullOperatorSessionEndsInExit) {
  Driver d;
  drive_to(d, MS::kReady);
  EXPECT_EQ(d.event(OE::kKick).state, MS::kTeleop);          // start
  EXPECT_EQ(d.event(OE::kHandsTogether).state, MS::kPause);  // pause
  EXPECT_EQ(d.event(OE::kKick).state, MS::kTeleop);          // resume
  EXPECT_EQ(d.event(OE::kHandsApart).state, MS::kHome);      // home
  SupervisorInput home;
  home.at_target = true;
  EXPECT_EQ(d.step(home).state, MS::kReady);
  EXPECT_EQ(d.event(OE::kHandsApart).state, MS::kRelease);  // release
  SupervisorInput open;
  open.at_target = true;
  EXPECT_EQ(d.step(open).state, MS::kReleased);
  EXPECT_EQ(d.event(OE::kKick).state, MS::kExit);  // exit
  EXPECT_TRUE(d.sup.finished());
  EXPECT_EQ(d.sup.cause(), BreakCause::kNone);
  // Terminal: nothing moves it any more.
  SupervisorInput all;
  all.slip = all.crush = all.robot_link_lost = true;
  all.event = OE::kKick;
  EXPECT_FALSE(d.step(all).changed);
  EXPECT_EQ(d.sup.state(), MS::kExit);
}

TEST(Supervisor, TrackingLostPausesAndNeverReleases) {
  Driver d;
  drive_to(d, MS::kTeleop);
  SupervisorInput lost;
  lost.operator_tracked = false;
  EXPECT_EQ(d.step(lost).state, MS::kPause);
  // While lost: a (spurious) hands-apart in pause homes at most; a kick cannot resume.
  lost.event = OE::kKick;
  EXPECT_EQ(d.step(lost).state, MS::kPause);
  // Tracked again: resume takes the gesture.
  EXPECT_EQ(d.event(OE::kKick).state, MS::kTeleop);
  // Ready needs a tracked operator to start.
  Driver r;
  drive_to(r, MS::kReady);
  SupervisorInput untracked;
  untracked.operator_tracked = false;
  untracked.event = OE::kKick;
  EXPECT_EQ(r.step(untracked).state, MS::kReady);
  // No path from tracking loss leads to release.
  for (MS s : {MS::kTeleop, MS::kPause}) {
    Driver x;
    drive_to(x, s);
    for (int i = 0; i < 100; ++i) EXPECT_NE(x.step(lost).state, MS::kRelease);
  }
}

TEST(Supervisor, EveryLoopBreakHasItsReaction) {
  struct Case {
    const char* name;
    MS from;
    void (*set)(SupervisorInput&);
    BreakCause cause;
    MS to;
    Reaction reaction;
  };
  const std::vector<Case> cases = {
      {"slip in teleop", MS::kTeleop, [](SupervisorInput& i) { i.slip = true; }, BreakCause::kSlip, MS::kSafeHold,
       Reaction::kHoldKeepSqueeze},
      {"crush in lift", MS::kLift, [](SupervisorInput& i) { i.crush = true; }, BreakCause::kCrush, MS::kSafeHold,
       Reaction::kEaseSqueeze},
      {"contact lost at home", MS::kHome, [](SupervisorInput& i) { i.contact_lost = true; }, BreakCause::kContactLost,
       MS::kSafeHold, Reaction::kHoldPosition},
      {"stale sensor in pause", MS::kPause, [](SupervisorInput& i) { i.sensor_fault = true; }, BreakCause::kSensorFault,
       MS::kSafeHold, Reaction::kHoldPosition},
      {"stale sensor in locate", MS::kLocate, [](SupervisorInput& i) { i.sensor_fault = true; },
       BreakCause::kSensorFault, MS::kSafeHold, Reaction::kHoldPosition},
      {"force regulation in squeeze", MS::kSqueeze, [](SupervisorInput& i) { i.force_regulation = true; },
       BreakCause::kForceRegulation, MS::kSafeHold, Reaction::kHoldPosition},
      {"link lost in ready", MS::kReady, [](SupervisorInput& i) { i.robot_link_lost = true; },
       BreakCause::kRobotLinkLost, MS::kStopped, Reaction::kStop},
      {"controller failed in home", MS::kHome, [](SupervisorInput& i) { i.control_fault = true; },
       BreakCause::kControlFault, MS::kStopped, Reaction::kStop},
      {"link lost in locate", MS::kLocate, [](SupervisorInput& i) { i.robot_link_lost = true; },
       BreakCause::kRobotLinkLost, MS::kStopped, Reaction::kStop},
      {"non-finite joint angles in locate", MS::kLocate, [](SupervisorInput& i) { i.robot_measurement_invalid = true; },
       BreakCause::kRobotMeasurementInvalid, MS::kStopped, Reaction::kStop},
      {"non-finite joint angles in teleop", MS::kTeleop, [](SupervisorInput& i) { i.robot_measurement_invalid = true; },
       BreakCause::kRobotMeasurementInvalid, MS::kStopped, Reaction::kStop},
  };
  for (const Case& c : cases) {
    Driver d;
    drive_to(d, c.from);
    SupervisorInput in;
    c.set(in);
    const SupervisorOutput out = d.step(in);
    EXPECT_TRUE(out.changed) << c.name;
    EXPECT_EQ(out.state, c.to) << c.name;
    EXPECT_EQ(out.cause, c.cause) << c.name;
    EXPECT_EQ(out.reaction, c.reaction) << c.name;
    EXPECT_EQ(Supervisor::reaction_of(c.cause), c.reaction) << c.name;
    EXPECT_TRUE(d.sup.finished()) << c.name;
  }
  // The link wins over everything else in the same cycle.
  Driver d;
  drive_to(d, MS::kTeleop);
  SupervisorInput both;
  both.slip = both.crush = both.robot_link_lost = true;
  EXPECT_EQ(d.step(both).cause, BreakCause::kRobotLinkLost);
  // Contact lost wins over slip: with a pad touching nothing, the slip reaction's squeeze law
  // would close it on air.
  Driver e;
  drive_to(e, MS::kTeleop);
  SupervisorInput gone;
  gone.slip = gone.contact_lost = true;
  EXPECT_EQ(e.step(gone).cause, BreakCause::kContactLost);
  EXPECT_EQ(e.sup.reaction(), Reaction::kHoldPosition);
}

TEST(Supervisor, MonitorFlagsDoNotBreakWhereTheyAreExpected) {
  // During the approach and the release the pads touch or leave the object: contact and squeeze
  // flags are not faults there; nothing is held in locate or after release.
  for (MS s : {MS::kLocate, MS::kApproach, MS::kRelease, MS::kReleased}) {
    Driver d;
    drive_to(d, s);
    SupervisorInput in;
    in.slip = in.crush = in.contact_lost = in.force_regulation = true;
    EXPECT_FALSE(d.step(in).changed) << to_string(s);
    EXPECT_EQ(d.sup.cause(), BreakCause::kNone);
  }
}

TEST(Supervisor, TimeoutsBreakTheLoop) {
  SupervisorParams p;
  p.locate_timeout_s = 1.0;
  p.approach_timeout_s = 1.0;
  p.motion_timeout_s = 1.0;
  {
    Driver d{Supervisor(p)};
    int cycles = 0;
    while (d.sup.state() == MS::kLocate && cycles < 2000) {
      d.step();
      ++cycles;
    }
    EXPECT_EQ(d.sup.state(), MS::kSafeHold);
    EXPECT_EQ(d.sup.cause(), BreakCause::kObjectNotFound);
    EXPECT_NEAR(cycles * 0.002, 1.0, 0.006);  // within 3 cycles of the timeout
  }
  {
    Driver d{Supervisor(p)};
    drive_to(d, MS::kApproach);
    for (int i = 0; i < 600; ++i) d.step();
    EXPECT_EQ(d.sup.cause(), BreakCause::kGraspFailed);
    EXPECT_EQ(d.sup.reaction(), Reaction::kHoldPosition);
  }
  {
    // A pad that travelled its limit without contact fails the grasp at once, not at the timeout.
    Driver d{Supervisor(p)};
    drive_to(d, MS::kApproach);
    for (int i = 0; i < 10; ++i) d.step();
    EXPECT_EQ(d.sup.state(), MS::kApproach);
    SupervisorInput in;
    in.approach_exhausted = true;
    const SupervisorOutput out = d.step(in);
    EXPECT_TRUE(out.changed);
    EXPECT_EQ(d.sup.state(), MS::kSafeHold);
    EXPECT_EQ(d.sup.cause(), BreakCause::kGraspFailed);
  }
  for (MS s : {MS::kLift, MS::kHome}) {
    Driver d{Supervisor(p)};
    drive_to(d, s);
    for (int i = 0; i < 600; ++i) d.step();
    EXPECT_EQ(d.sup.cause(), BreakCause::kTargetNotReached) << to_string(s);
  }
  // Ready, teleop and pause wait for the operator as long as it takes.
  for (MS s : {MS::kReady, MS::kTeleop, MS::kPause}) {
    Driver d{Supervisor(p)};
    drive_to(d, s);
    for (int i = 0; i < 2000; ++i) d.step();
    EXPECT_EQ(d.sup.state(), s);
  }
}

TEST(Supervisor, TimeInStateAddsUpToTheRun) {
  Driver d;
  drive_to(d, MS::kTeleop);
  for (int i = 0; i < 500; ++i) d.step();
  double sum = 0.0;
  for (double v : d.sup.time_in_state_s()) sum += v;
  EXPECT_NEAR(sum, d.t - 0.002, 1e-9);  // the first step starts the clock
  EXPECT_NEAR(d.sup.time_in_state_s()[static_cast<std::size_t>(MS::kTeleop)], 500 * 0.002, 0.003);
}

}  // namespace
}  // namespace dualarm::control
