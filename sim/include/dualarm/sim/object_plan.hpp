#pragma once
/// @file A scripted motion of the held object, for the scenarios without an operator (pick, and
/// the grasp scenarios after the lift): each waypoint is commanded to the mission in kReady
/// (MissionCycle::set_object_goal, rate-limited there), held hold_s once the mission reports it
/// reached (at_goal: the command there and the object within the at-target tolerance), then the
/// next. Runs on the cycle thread after each mission step; no allocation after construction.

#include <dualarm/firmware/mission.hpp>

#include <cstddef>
#include <vector>

namespace dualarm::sim {

/// One target of the object's motion and how long it is held once reached [s].
struct ObjectWaypoint {
  control::Transform X_BO{};
  double hold_s = 0.0;
};

class ObjectPlan {
 public:
  /// @param timeout_s a waypoint not reached this long after it was commanded ends the plan
  /// (timed_out()).
  explicit ObjectPlan(std::vector<ObjectWaypoint> waypoints, double timeout_s = 60.0)
      : waypoints_(std::move(waypoints)), timeout_s_(timeout_s) {}

  /// Call after each mission step while the mission is in kReady, at time t [s].
  /// @return true once the last waypoint has been held (or the plan timed out).
  bool update(firmware::MissionCycle& mission, double t) noexcept;

  bool done() const noexcept { return done_; }
  bool timed_out() const noexcept { return timed_out_; }
  bool empty() const noexcept { return waypoints_.empty(); }
  std::size_t size() const noexcept { return waypoints_.size(); }
  /// The waypoint commanded now (== size() when done).
  std::size_t next() const noexcept { return next_; }

 private:
  std::vector<ObjectWaypoint> waypoints_;
  double timeout_s_;
  std::size_t next_ = 0;
  double since_ = -1.0;  ///< -1: not commanded yet; 0: commanded, not reached; > 0: reached at
  double commanded_at_ = 0.0;
  bool done_ = false;
  bool timed_out_ = false;
};

}  // namespace dualarm::sim
