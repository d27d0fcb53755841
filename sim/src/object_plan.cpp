#include <dualarm/sim/object_plan.hpp>

namespace dualarm::sim {

bool ObjectPlan::update(firmware::MissionCycle& mission, double t) noexcept {
  if (done_) return true;
  if (waypoints_.empty()) return done_ = true;
  if (since_ < 0.0) {
    mission.set_object_goal(waypoints_[next_].X_BO);
    since_ = 0.0;
    commanded_at_ = t;
  } else if (since_ == 0.0 && mission.at_goal()) {
    since_ = t;
  } else if (since_ > 0.0 && t - since_ >= waypoints_[next_].hold_s) {
    since_ = -1.0;
    if (++next_ == waypoints_.size()) done_ = true;
  }
  if (!done_ && since_ == 0.0 && t - commanded_at_ > timeout_s_) {
    timed_out_ = true;
    done_ = true;
  }
  return done_;
}

}  // namespace dualarm::sim
