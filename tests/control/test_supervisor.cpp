// The Fig. 11 supervisor: every transition of the table, every loop break and its reaction, the
// gestures that mean nothing in a state, tracking loss, timeouts, time accounting.
#include <dualarm/control/supervisor.hpp>

#include <gtest/gtest.h>

#include <vector>

namespace dualarm::control {
namespace {

using S = MissionState;
using E = OperatorEvent;

// Drives a supervisor cycle by cycle (2 ms) with one input mutated per call.
struct Driver {
  Supervisor sup;
  double t = 0.0;
  SupervisorOutput step(SupervisorInput in = {}) {
    in.t_s = t;
    t += 0.002;
    return sup.step(in);
  }
  SupervisorOutput event(E e) {
    SupervisorInput in;
    in.event = e;
    return step(in);
  }
};

// Takes a fresh supervisor to `target` through the normal path.
void drive_to(Driver& d, S target) {
  const std::vector<S> path = {S::kLocate, S::kApproach, S::kSqueeze, S::kLift, S::kHome, S::kReady};
  d.step();
  for (std::size_t i = 1; i < path.size() && d.sup.state() != target; ++i) {
    SupervisorInput in;
    switch (d.sup.state()) {
      case S::kLocate: in.aligned = true; break;
      case S::kApproach: in.in_contact = true; break;
      case S::kSqueeze: in.squeeze_settled = true; break;
      case S::kLift: in.lifted = true; break;
      case S::kHome: in.at_target = true; break;
      default: break;
    }
    const SupervisorOutput out = d.step(in);
    ASSERT_TRUE(out.changed);
    ASSERT_EQ(out.state, path[i]);
  }
  if (target == S::kTeleop) d.event(E::kKick);
  if (target == S::kPause) {
    d.event(E::kKick);
    d.event(E::kHandsTogether);
  }
  if (target == S::kRelease) d.event(E::kHandsApart);
  if (target == S::kReleased) {
    d.event(E::kHandsApart);
    SupervisorInput in;
    in.at_target = true;
    d.step(in);
  }
  ASSERT_EQ(d.sup.state(), target);
}

TEST(Supervisor, NormalPathFollowsFig11) {
  Driver d;
  EXPECT_EQ(d.step().state, S::kLocate);
  // Nothing moves a state without its condition.
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(d.step().changed);
  drive_to(d, S::kReady);
  EXPECT_EQ(d.sup.transitions(), 5u);
  EXPECT_EQ(d.sup.cause(), BreakCause::kNone);
  EXPECT_FALSE(d.sup.finished());
}

TEST(Supervisor, GestureTableDependsOnTheState) {
  struct Row {
    S from;
    E event;
    S to;
  };
  const std::vector<Row> table = {
      {S::kReady, E::kKick, S::kTeleop},        {S::kReady, E::kHandsApart, S::kRelease},
      {S::kReady, E::kHandsTogether, S::kReady}, {S::kTeleop, E::kHandsTogether, S::kPause},
      {S::kTeleop, E::kHandsApart, S::kHome},   {S::kTeleop, E::kKick, S::kTeleop},
      {S::kPause, E::kKick, S::kTeleop},        {S::kPause, E::kHandsApart, S::kHome},
      {S::kPause, E::kHandsTogether, S::kPause}, {S::kReleased, E::kKick, S::kExit},
      {S::kReleased, E::kHandsApart, S::kReleased}, {S::kReleased, E::kHandsTogether, S::kReleased},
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
  for (S s : {S::kLocate, S::kApproach, S::kSqueeze, S::kLift, S::kHome, S::kRelease})
    for (E e : {E::kKick, E::kHandsTogether, E::kHandsApart}) EXPECT_EQ(Supervisor::on_event(s, e), s);
}

TEST(Supervisor, FullOperatorSessionEndsInExit) {
  Driver d;
  drive_to(d, S::kReady);
  EXPECT_EQ(d.event(E::kKick).state, S::kTeleop);          // start
  EXPECT_EQ(d.event(E::kHandsTogether).state, S::kPause);  // pause
  EXPECT_EQ(d.event(E::kKick).state, S::kTeleop);          // resume
  EXPECT_EQ(d.event(E::kHandsApart).state, S::kHome);      // home
  SupervisorInput home;
  home.at_target = true;
  EXPECT_EQ(d.step(home).state, S::kReady);
  EXPECT_EQ(d.event(E::kHandsApart).state, S::kRelease);   // release
  SupervisorInput open;
  open.at_target = true;
  EXPECT_EQ(d.step(open).state, S::kReleased);
  EXPECT_EQ(d.event(E::kKick).state, S::kExit);            // exit
  EXPECT_TRUE(d.sup.finished());
  EXPECT_EQ(d.sup.cause(), BreakCause::kNone);
  // Terminal: nothing moves it any more.
  SupervisorInput all;
  all.slip = all.crush = all.robot_link_lost = true;
  all.event = E::kKick;
  EXPECT_FALSE(d.step(all).changed);
  EXPECT_EQ(d.sup.state(), S::kExit);
}

TEST(Supervisor, TrackingLostPausesAndNeverReleases) {
  Driver d;
  drive_to(d, S::kTeleop);
  SupervisorInput lost;
  lost.operator_tracked = false;
  EXPECT_EQ(d.step(lost).state, S::kPause);
  // While lost: a (spurious) hands-apart in pause homes at most; a kick cannot resume.
  lost.event = E::kKick;
  EXPECT_EQ(d.step(lost).state, S::kPause);
  // Tracked again: resume takes the gesture.
  EXPECT_EQ(d.event(E::kKick).state, S::kTeleop);
  // Ready needs a tracked operator to start.
  Driver r;
  drive_to(r, S::kReady);
  SupervisorInput untracked;
  untracked.operator_tracked = false;
  untracked.event = E::kKick;
  EXPECT_EQ(r.step(untracked).state, S::kReady);
  // No path from tracking loss leads to release.
  for (S s : {S::kTeleop, S::kPause}) {
    Driver x;
    drive_to(x, s);
    for (int i = 0; i < 100; ++i) EXPECT_NE(x.step(lost).state, S::kRelease);
  }
}

TEST(Supervisor, EveryLoopBreakHasItsReaction) {
  struct Case {
    const char* name;
    S from;
    void (*set)(SupervisorInput&);
    BreakCause cause;
    S to;
    Reaction reaction;
  };
  const std::vector<Case> cases = {
      {"slip in teleop", S::kTeleop, [](SupervisorInput& i) { i.slip = true; }, BreakCause::kSlip, S::kSafeHold,
       Reaction::kHoldKeepSqueeze},
      {"crush in lift", S::kLift, [](SupervisorInput& i) { i.crush = true; }, BreakCause::kCrush, S::kSafeHold,
       Reaction::kEaseSqueeze},
      {"contact lost at home", S::kHome, [](SupervisorInput& i) { i.contact_lost = true; }, BreakCause::kContactLost,
       S::kSafeHold, Reaction::kHoldPosition},
      {"stale sensor in pause", S::kPause, [](SupervisorInput& i) { i.sensor_fault = true; }, BreakCause::kSensorFault,
       S::kSafeHold, Reaction::kHoldPosition},
      {"stale sensor in locate", S::kLocate, [](SupervisorInput& i) { i.sensor_fault = true; },
       BreakCause::kSensorFault, S::kSafeHold, Reaction::kHoldPosition},
      {"force regulation in squeeze", S::kSqueeze, [](SupervisorInput& i) { i.force_regulation = true; },
       BreakCause::kForceRegulation, S::kSafeHold, Reaction::kHoldPosition},
      {"link lost in ready", S::kReady, [](SupervisorInput& i) { i.robot_link_lost = true; },
       BreakCause::kRobotLinkLost, S::kStopped, Reaction::kStop},
      {"controller failed in home", S::kHome, [](SupervisorInput& i) { i.control_fault = true; },
       BreakCause::kControlFault, S::kStopped, Reaction::kStop},
      {"link lost in locate", S::kLocate, [](SupervisorInput& i) { i.robot_link_lost = true; },
       BreakCause::kRobotLinkLost, S::kStopped, Reaction::kStop},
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
  drive_to(d, S::kTeleop);
  SupervisorInput both;
  both.slip = both.crush = both.robot_link_lost = true;
  EXPECT_EQ(d.step(both).cause, BreakCause::kRobotLinkLost);
}

TEST(Supervisor, MonitorFlagsDoNotBreakWhereTheyAreExpected) {
  // During the approach and the release the pads touch or leave the object: contact and squeeze
  // flags are not faults there; nothing is held in locate or after release.
  for (S s : {S::kLocate, S::kApproach, S::kRelease, S::kReleased}) {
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
    while (d.sup.state() == S::kLocate && cycles < 2000) {
      d.step();
      ++cycles;
    }
    EXPECT_EQ(d.sup.state(), S::kSafeHold);
    EXPECT_EQ(d.sup.cause(), BreakCause::kObjectNotFound);
    EXPECT_NEAR(cycles * 0.002, 1.0, 0.006);  // within 3 cycles of the timeout
  }
  {
    Driver d{Supervisor(p)};
    drive_to(d, S::kApproach);
    for (int i = 0; i < 600; ++i) d.step();
    EXPECT_EQ(d.sup.cause(), BreakCause::kGraspFailed);
    EXPECT_EQ(d.sup.reaction(), Reaction::kHoldPosition);
  }
  for (S s : {S::kLift, S::kHome}) {
    Driver d{Supervisor(p)};
    drive_to(d, s);
    for (int i = 0; i < 600; ++i) d.step();
    EXPECT_EQ(d.sup.cause(), BreakCause::kTargetNotReached) << to_string(s);
  }
  // Ready, teleop and pause wait for the operator as long as it takes.
  for (S s : {S::kReady, S::kTeleop, S::kPause}) {
    Driver d{Supervisor(p)};
    drive_to(d, s);
    for (int i = 0; i < 2000; ++i) d.step();
    EXPECT_EQ(d.sup.state(), s);
  }
}

TEST(Supervisor, TimeInStateAddsUpToTheRun) {
  Driver d;
  drive_to(d, S::kTeleop);
  for (int i = 0; i < 500; ++i) d.step();
  double sum = 0.0;
  for (double v : d.sup.time_in_state_s()) sum += v;
  EXPECT_NEAR(sum, d.t - 0.002, 1e-9);  // the first step starts the clock
  EXPECT_NEAR(d.sup.time_in_state_s()[static_cast<std::size_t>(S::kTeleop)], 500 * 0.002, 0.003);
}

}  // namespace
}  // namespace dualarm::control
