#pragma once
/// @file Gestures and the operator's hands (paper Sec. V.D, Fig. 12): from skeleton frames
/// (control/skeleton.hpp, tracker frame K, metres) to the three gestures the supervisor takes
/// (control/supervisor.hpp) and to a smoothed "hands pose" that teleoperation maps onto the object
/// (vision/teleop.hpp). Runs in the operator thread (vision/operator_pipeline.hpp); nothing here
/// allocates, so it can be tested under the interposer too. docs/operator.md.
///
/// Gestures, each with an on threshold, an off threshold (hysteresis), a dwell (the condition must
/// hold this long) and a refractory period after any recognised gesture:
///  - kick: the left ankle's offset from the left hip, against the mirror image of the right
///    ankle's offset from the right hip (so standing, walking and leaning cancel): > kick_on_m;
///  - hands together: hand-to-hand distance < together_on_m;
///  - hands apart: hand-to-hand distance > apart_on_ratio x shoulder width (the operator's size).
/// A gesture fires once when its dwell completes; it can fire again only after its condition
/// cleared (off threshold) and the refractory period passed. Tracking lost (no usable frame for
/// lost_timeout_s) clears every dwell: a gesture never completes across a loss.

#include <dualarm/control/skeleton.hpp>
#include <dualarm/control/supervisor.hpp>
#include <dualarm/control/types.hpp>

#include <array>
#include <cstdint>

namespace dualarm::vision {

struct GestureParams {
  double min_confidence = 0.5;  ///< a frame is usable when its key joints are at least this [-]
  double lost_timeout_s = 0.3;  ///< no usable frame this long: tracking lost [s]
  double kick_on_m = 0.20, kick_off_m = 0.10, kick_dwell_s = 0.10;
  double together_on_m = 0.12, together_off_m = 0.20, together_dwell_s = 0.5;
  double apart_on_ratio = 2.8, apart_off_ratio = 2.3, apart_dwell_s = 0.5;  ///< x shoulder width
  double refractory_s = 1.5;                                                ///< after any recognised gesture [s]
};

/// What one frame (or a frame's absence) changed.
struct GestureUpdate {
  control::OperatorEvent event = control::OperatorEvent::kNone;  ///< recognised on this frame
  bool tracked = false;                                          ///< the operator is tracked after this update
  bool tracking_changed = false;
};

struct GestureCounters {
  std::array<std::uint32_t, static_cast<std::size_t>(control::OperatorEvent::kCount)> recognised{};
  std::uint32_t refractory_suppressed = 0;  ///< a gesture's dwell completed inside the refractory period
  std::uint32_t unusable_frames = 0;        ///< key joints below min_confidence or non-finite
  std::uint32_t tracking_losses = 0;
};

/// The gesture recogniser. State is a few doubles; every call is noexcept and allocation-free.
class GestureRecognizer {
 public:
  explicit GestureRecognizer(const GestureParams& params = {}) noexcept : p_(params) {}

  /// One tracker frame (its t_capture_ns must not decrease).
  GestureUpdate update(const control::SkeletonFrame& frame) noexcept;
  /// No frame at time now_ns: checks the tracking timeout.
  GestureUpdate tick(std::int64_t now_ns) noexcept;

  bool tracked() const noexcept { return tracked_; }
  const GestureCounters& counters() const noexcept { return counters_; }
  const GestureParams& params() const noexcept { return p_; }

  /// The measures behind the gestures, for tests and logs [m].
  static double kick_measure_m(const control::SkeletonFrame& f) noexcept;
  static double hand_distance_m(const control::SkeletonFrame& f) noexcept;
  static double shoulder_width_m(const control::SkeletonFrame& f) noexcept;
  /// Key joints (hands, shoulders, hips, ankles) finite and at least min_confidence.
  bool usable(const control::SkeletonFrame& f) const noexcept;

 private:
  struct Dwell {
    bool armed = true;  ///< the condition has cleared since the last firing
    bool on = false;
    double since_s = 0.0;
  };
  /// @return true when the gesture's dwell completes on this frame.
  static bool advance(Dwell& d, bool on, bool off, double t_s, double dwell_s) noexcept;
  void clear() noexcept;
  GestureParams p_;
  Dwell kick_, together_, apart_;
  bool tracked_ = false;
  bool have_frame_ = false;
  double last_usable_s_ = 0.0;
  double last_event_s_ = -1e9;
  GestureCounters counters_{};
};

/// The operator's "hands pose" in K: the midpoint of the hands, and a frame whose x axis runs
/// from the left hand to the right hand and whose z axis is the tracker's up (y_K) made
/// orthogonal to it. Teleoperation moves the object by this pose's change since the clutch.
struct HandsPose {
  control::Vector3d p_KH_K = control::Vector3d::Zero();  ///< midpoint [m]
  control::Matrix3d R_KH = control::Matrix3d::Identity();
  double width_m = 0.0;  ///< hand-to-hand distance [m]
  std::int64_t t_ns = 0;
  bool valid = false;
};

/// @return the raw hands pose of a frame (valid when both hands are usable and apart > 5 cm).
HandsPose hands_pose(const control::SkeletonFrame& f, double min_confidence) noexcept;

/// The 1 Euro filter (Casiez, Roussel, Vogel, CHI 2012) on N values: a low-pass whose cut-off
/// rises with the speed, so slow motion is smooth and fast motion lags little.
template <int N>
class OneEuroFilter {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  OneEuroFilter(double min_cutoff_hz = 1.0, double beta = 0.5, double d_cutoff_hz = 1.0) noexcept
      : min_cutoff_(min_cutoff_hz), beta_(beta), d_cutoff_(d_cutoff_hz) {}
  void reset() noexcept { init_ = false; }
  /// @param t_s sample time [s], increasing. @return the filtered value.
  Vec filter(const Vec& x, double t_s) noexcept {
    if (!init_ || t_s <= t_prev_) {
      init_ = true;
      x_ = x;
      dx_.setZero();
      t_prev_ = t_s;
      return x_;
    }
    const double dt = t_s - t_prev_;
    t_prev_ = t_s;
    const Vec dx = (x - x_) / dt;
    dx_ += alpha(d_cutoff_, dt) * (dx - dx_);
    const double cutoff = min_cutoff_ + beta_ * dx_.norm();
    x_ += alpha(cutoff, dt) * (x - x_);
    return x_;
  }
  const Vec& value() const noexcept { return x_; }

 private:
  static double alpha(double cutoff_hz, double dt) noexcept {
    const double tau = 1.0 / (2.0 * 3.14159265358979323846 * cutoff_hz);
    return 1.0 / (1.0 + tau / dt);
  }
  double min_cutoff_, beta_, d_cutoff_;
  bool init_ = false;
  double t_prev_ = 0.0;
  Vec x_ = Vec::Zero();
  Vec dx_ = Vec::Zero();
};

/// Smooths a stream of hands poses: the midpoint and the hand-to-hand axis each through a 1 Euro
/// filter, the frame rebuilt from the filtered axis.
class HandsFilter {
 public:
  HandsFilter(double min_cutoff_hz = 1.0, double beta = 2.0) noexcept
      : p_(min_cutoff_hz, beta), axis_(min_cutoff_hz, beta) {}
  void reset() noexcept {
    p_.reset();
    axis_.reset();
  }
  HandsPose filter(const HandsPose& raw) noexcept;

 private:
  OneEuroFilter<3> p_;
  OneEuroFilter<3> axis_;
};

}  // namespace dualarm::vision
