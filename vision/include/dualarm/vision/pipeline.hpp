#pragma once
/// @file One camera's vision pipeline: grab -> detect -> reject -> per-tag IPPE -> vote ->
/// refine, in its own lower-priority thread, and the results' way to the 500 Hz cycle through a
/// bounded lock-free SPSC queue. The cycle never waits: it pops what is there and drops results
/// older than a maximum age. docs/vision.md.

#include <dualarm/control/camera.hpp>
#include <dualarm/control/tag_layout.hpp>
#include <dualarm/control/types.hpp>
#include <dualarm/vision/detector.hpp>
#include <dualarm/vision/plane_pose.hpp>
#include <dualarm/control/spsc_ring.hpp>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

namespace dualarm::vision {

/// Largest number of tag planes a result reports (an object's two contacts).
inline constexpr std::size_t kMaxPlanes = 2;

/// One plane of one frame, in the camera frame at capture time (fixed size, for the queue).
struct PlaneResult {
  bool valid = false;
  control::Transform X_CP;         ///< plane in C
  control::Transform X_CG_target;  ///< its target tag in C
  int num_accepted = 0;            ///< accepted tags of this plane
  int num_votes = 0;               ///< tags that agreed with the voted normal
  std::uint32_t voter_mask = 0;    ///< bit i: tag i of the plane (0 = target) voted
  double rms_px = 0.0;             ///< corner reprojection RMS of X_CP over the voters [px]
  double confidence = 0.0;         ///< plane_pose.hpp, in [0, 1]
};

/// What a pipeline delivers per processed frame.
struct VisionResult {
  control::Arm arm = control::Arm::kLeft;  ///< whose wrist camera
  std::int64_t t_capture_ns = 0;           ///< capture time of the frame (robot clock) [ns]
  std::uint32_t sequence = 0;              ///< the frame's sequence
  int num_detections = 0;                  ///< all detections, accepted or not
  int num_rejected = 0;
  std::array<PlaneResult, kMaxPlanes> planes{};
  std::size_t num_planes = 0;  ///< = min(layout planes, kMaxPlanes)
};

using ResultQueue = control::SpscRing<VisionResult, 8>;

struct PipelineParams {
  control::Arm arm = control::Arm::kLeft;
  DetectorParams detector;
  RejectionParams rejection;
  VoteParams vote;
  std::int64_t grab_timeout_ns = 50'000'000;  ///< bound of one CameraSource::grab() [ns]
  std::int64_t idle_sleep_ns = 2'000'000;     ///< sleep after kNoFrame when grab does not wait [ns]
  int nice_increment = 5;                     ///< the thread's niceness above the process's (best effort)
};

/// The per-frame work of a pipeline, without the thread: usable on its own (tests, benchmark,
/// the `dualarm vision` command). Not real-time (allocates inside libapriltag and OpenCV).
class FrameProcessor {
 public:
  /// @throws std::invalid_argument (bad detector parameters, more planes than kMaxPlanes).
  FrameProcessor(const control::CameraIntrinsics& K, const control::TagLayout& layout, const PipelineParams& params);

  /// Processes one frame into `out` (capture time and sequence copied from the frame).
  void process(const control::GrayFrame& frame, VisionResult& out);

  /// The detections of the last process() call.
  [[nodiscard]] const std::vector<TagDetection>& detections() const noexcept { return detections_; }
  [[nodiscard]] TagDetector& detector() noexcept { return detector_; }

 private:
  control::CameraIntrinsics K_;
  control::TagLayout layout_;
  PipelineParams params_;
  TagDetector detector_;
  std::vector<TagDetection> detections_;
};

/// Counters of a running pipeline (read from any thread).
struct PipelineStats {
  std::uint64_t frames = 0;       ///< frames processed
  std::uint64_t pushed = 0;       ///< results queued
  std::uint64_t queue_full = 0;   ///< results dropped because the cycle did not pop
  std::uint64_t grab_errors = 0;  ///< kError / kClosed / kWrongSize from the camera
};

/// A camera's pipeline in its own thread. The camera must outlive the pipeline; the queue is
/// read by exactly one consumer (the cycle).
class CameraPipeline {
 public:
  /// @throws as FrameProcessor.
  CameraPipeline(control::CameraSource& camera, const control::TagLayout& layout, const PipelineParams& params);
  ~CameraPipeline();  ///< stops and joins
  CameraPipeline(const CameraPipeline&) = delete;
  CameraPipeline& operator=(const CameraPipeline&) = delete;

  /// Starts the thread (once). @throws std::system_error if it cannot be created.
  void start();
  /// Asks the thread to stop and joins it (waits at most one grab bound plus one frame's work).
  void stop();

  /// The cycle's side of the queue. @note pop with ResultReader or try_pop only; real-time safe.
  [[nodiscard]] ResultQueue& results() noexcept { return queue_; }
  [[nodiscard]] PipelineStats stats() const noexcept;

 private:
  void run();

  control::CameraSource& camera_;
  PipelineParams params_;
  FrameProcessor processor_;
  control::GrayFrame frame_;
  ResultQueue queue_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> frames_{0}, pushed_{0}, queue_full_{0}, grab_errors_{0};
  std::thread thread_;
};

/// What the cycle got from a queue this cycle.
enum class ReadStatus : std::uint8_t {
  kFresh = 0,  ///< `latest` was updated with a result younger than max_age
  kNone,       ///< nothing new (`latest` unchanged)
  kStale,      ///< only results older than max_age arrived; they were dropped
};

/// The cycle's consumer of one pipeline's queue: drains it every cycle, keeps the newest result
/// and drops results by age. Fixed size. @note Real-time safe: no allocation, no locks, no throw.
class ResultReader {
 public:
  explicit ResultReader(std::int64_t max_age_ns = 200'000'000) noexcept : max_age_ns_(max_age_ns) {}

  /// Pops everything in `queue`; the newest result with now - t_capture <= max_age goes to
  /// latest(). @param now_ns the robot clock, the one capture times are on.
  ReadStatus update(ResultQueue& queue, std::int64_t now_ns) noexcept {
    VisionResult r;
    bool fresh = false;
    bool stale = false;
    while (queue.try_pop(r)) {
      if (now_ns - r.t_capture_ns > max_age_ns_) {
        stale = true;
        ++dropped_stale_;
        continue;
      }
      if (!has_ || r.t_capture_ns >= latest_.t_capture_ns) {
        latest_ = r;
        has_ = true;
        fresh = true;
      }
    }
    return fresh ? ReadStatus::kFresh : stale ? ReadStatus::kStale : ReadStatus::kNone;
  }

  /// True once a fresh result arrived and it is still within max_age at `now_ns`.
  [[nodiscard]] bool has_current(std::int64_t now_ns) const noexcept {
    return has_ && now_ns - latest_.t_capture_ns <= max_age_ns_;
  }
  [[nodiscard]] const VisionResult& latest() const noexcept { return latest_; }
  [[nodiscard]] std::uint64_t dropped_stale() const noexcept { return dropped_stale_; }

 private:
  std::int64_t max_age_ns_;
  VisionResult latest_{};
  bool has_ = false;
  std::uint64_t dropped_stale_ = 0;
};

/// The flange poses of the last N cycles, so that a result is placed with the forward kinematics
/// of its capture time (frames are 30-100 ms old when they arrive). Fixed size.
/// @tparam N entries per arm (e.g. 128 = 256 ms at 500 Hz).
template <std::size_t N>
class FlangePoseHistory {
 public:
  /// Records both flange poses at t_ns (non-decreasing). @note Real-time safe.
  void push(std::int64_t t_ns, const std::array<control::Transform, control::kNumArms>& X_BF) noexcept {
    entries_[next_ % N] = {t_ns, X_BF};
    ++next_;
  }
  /// The recorded pose nearest in time to t_ns (no interpolation: at 500 Hz the nearest entry is
  /// within 1 ms). @return false when empty or t_ns is older than the oldest entry kept.
  /// @note Real-time safe.
  bool at(std::int64_t t_ns, control::Arm arm, control::Transform& X_BF) const noexcept {
    if (next_ == 0) return false;
    const std::size_t count = next_ < N ? next_ : N;
    const std::size_t oldest = next_ - count;
    if (t_ns < entries_[oldest % N].t_ns) return false;
    std::size_t best = next_ - 1;
    std::int64_t best_dt = -1;
    for (std::size_t i = oldest; i < next_; ++i) {
      const std::int64_t dt = entries_[i % N].t_ns > t_ns ? entries_[i % N].t_ns - t_ns : t_ns - entries_[i % N].t_ns;
      if (best_dt < 0 || dt < best_dt) {
        best_dt = dt;
        best = i;
      }
    }
    X_BF = entries_[best % N].X_BF[static_cast<std::size_t>(control::arm_index(arm))];
    return true;
  }

 private:
  struct Entry {
    std::int64_t t_ns = 0;
    std::array<control::Transform, control::kNumArms> X_BF{};
  };
  std::array<Entry, N> entries_{};
  std::size_t next_ = 0;
};

}  // namespace dualarm::vision
