#include <dualarm/vision/gestures.hpp>

#include <algorithm>
#include <cmath>

namespace dualarm::vision {

using control::SkeletonFrame;
using control::SkeletonJoint;
using control::Vector3d;
using J = SkeletonJoint;

namespace {

constexpr std::array<J, 8> kKeyJoints = {J::kHandLeft, J::kHandRight, J::kShoulderLeft, J::kShoulderRight,
                                         J::kHipLeft,  J::kHipRight,  J::kAnkleLeft,    J::kAnkleRight};

double seconds(std::int64_t t_ns) noexcept { return static_cast<double>(t_ns) * 1e-9; }

}  // namespace

double GestureRecognizer::kick_measure_m(const SkeletonFrame& f) noexcept {
  // The left ankle from the left hip, against the right ankle from the right hip mirrored across
  // the body's left-right axis (x_K): standing still, walking or leaning cancel.
  const Vector3d d_L = f.p(J::kAnkleLeft) - f.p(J::kHipLeft);
  Vector3d d_R = f.p(J::kAnkleRight) - f.p(J::kHipRight);
  d_R.x() = -d_R.x();
  const Vector3d v = d_L - d_R;
  // Up (y_K) or towards the tracker (-z_K, the operator faces it); a right-leg kick is negative.
  return std::max(v.y(), -v.z());
}

double GestureRecognizer::hand_distance_m(const SkeletonFrame& f) noexcept {
  return (f.p(J::kHandLeft) - f.p(J::kHandRight)).norm();
}

double GestureRecognizer::shoulder_width_m(const SkeletonFrame& f) noexcept {
  return (f.p(J::kShoulderLeft) - f.p(J::kShoulderRight)).norm();
}

bool GestureRecognizer::usable(const SkeletonFrame& f) const noexcept {
  for (J j : kKeyJoints)
    if (!(f.c(j) >= p_.min_confidence) || !f.p(j).allFinite()) return false;
  return shoulder_width_m(f) > 0.1;  // a body, not a collapsed detection
}

bool GestureRecognizer::advance(Dwell& d, bool on, bool off, double t_s, double dwell_s) noexcept {
  if (off) {
    d.armed = true;
    d.on = false;
    return false;
  }
  if (!on) {
    d.on = false;  // between the thresholds: the dwell restarts, the arming stays as it was
    return false;
  }
  if (!d.on) {
    d.on = true;
    d.since_s = t_s;
  }
  if (d.armed && t_s - d.since_s >= dwell_s) {
    d.armed = false;
    return true;
  }
  return false;
}

void GestureRecognizer::clear() noexcept {
  kick_ = together_ = apart_ = Dwell{};
  // After a loss nothing is armed until its condition has been seen cleared.
  kick_.armed = together_.armed = apart_.armed = false;
}

GestureUpdate GestureRecognizer::tick(std::int64_t now_ns) noexcept {
  GestureUpdate u;
  const double t = seconds(now_ns);
  if (tracked_ && (!have_frame_ || t - last_usable_s_ > p_.lost_timeout_s)) {
    tracked_ = false;
    u.tracking_changed = true;
    ++counters_.tracking_losses;
    clear();
  }
  u.tracked = tracked_;
  return u;
}

GestureUpdate GestureRecognizer::update(const SkeletonFrame& f) noexcept {
  const double t = seconds(f.t_capture_ns);
  if (!usable(f)) {
    ++counters_.unusable_frames;
    return tick(f.t_capture_ns);
  }
  GestureUpdate u;
  if (!tracked_) {
    tracked_ = true;
    u.tracking_changed = true;
    if (!have_frame_) kick_.armed = together_.armed = apart_.armed = true;  // the first sight arms all
  }
  have_frame_ = true;
  last_usable_s_ = t;

  const double kick = kick_measure_m(f);
  const double hands = hand_distance_m(f);
  const double shoulders = shoulder_width_m(f);
  const bool fire_kick = advance(kick_, kick > p_.kick_on_m, kick < p_.kick_off_m, t, p_.kick_dwell_s);
  const bool fire_together = advance(together_, hands<p_.together_on_m, hands> p_.together_off_m, t,
                                     p_.together_dwell_s);
  const bool fire_apart = advance(apart_, hands > p_.apart_on_ratio * shoulders, hands < p_.apart_off_ratio * shoulders,
                                  t, p_.apart_dwell_s);
  control::OperatorEvent e = control::OperatorEvent::kNone;
  if (fire_kick) e = control::OperatorEvent::kKick;
  else if (fire_together) e = control::OperatorEvent::kHandsTogether;
  else if (fire_apart) e = control::OperatorEvent::kHandsApart;
  if (e != control::OperatorEvent::kNone) {
    if (t - last_event_s_ < p_.refractory_s) {
      ++counters_.refractory_suppressed;
    } else {
      last_event_s_ = t;
      ++counters_.recognised[static_cast<std::size_t>(e)];
      u.event = e;
    }
  }
  u.tracked = true;
  return u;
}

HandsPose hands_pose(const SkeletonFrame& f, double min_confidence) noexcept {
  HandsPose h;
  h.t_ns = f.t_capture_ns;
  const Vector3d& l = f.p(J::kHandLeft);
  const Vector3d& r = f.p(J::kHandRight);
  if (!(f.c(J::kHandLeft) >= min_confidence) || !(f.c(J::kHandRight) >= min_confidence) || !l.allFinite() ||
      !r.allFinite())
    return h;
  Vector3d x = r - l;  // keeps its vertical part: tilting the hands rolls the object
  const Vector3d up = Vector3d::UnitY();
  if (x.norm() < 0.05) return h;
  x.normalize();
  Vector3d z = up - x * x.dot(up);
  if (z.norm() < 0.2) return h;  // hands one above the other: the frame is undefined
  z.normalize();
  h.R_KH.col(0) = x;
  h.R_KH.col(1) = z.cross(x);
  h.R_KH.col(2) = z;
  h.p_KH_K = 0.5 * (l + r);
  h.width_m = (r - l).norm();
  h.valid = true;
  return h;
}

HandsPose HandsFilter::filter(const HandsPose& raw) noexcept {
  if (!raw.valid) return raw;
  const double t = seconds(raw.t_ns);
  HandsPose out = raw;
  out.p_KH_K = p_.filter(raw.p_KH_K, t);
  Vector3d x = axis_.filter(raw.R_KH.col(0), t);
  const Vector3d up = Vector3d::UnitY();
  if (x.norm() < 1e-6) return raw;
  x.normalize();
  Vector3d z = up - x * x.dot(up);
  if (z.norm() < 1e-6) return raw;
  z.normalize();
  out.R_KH.col(0) = x;
  out.R_KH.col(1) = z.cross(x);
  out.R_KH.col(2) = z;
  return out;
}

}  // namespace dualarm::vision
