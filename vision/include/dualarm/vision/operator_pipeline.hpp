#pragma once
/// @file The operator thread: skeleton frames in, gestures and the smoothed hands pose out, to the
/// cycle through a lock-free SPSC queue (control::SpscRing). One command per frame (30 Hz) and one
/// per tracking change; the cycle pops them all every cycle and never waits.
///
/// Two ways to feed it:
///  - live: start(source) — the thread polls a control::SkeletonSource (the UDP stream driver)
///    every poll_ns on CLOCK_MONOTONIC and ticks the tracking timeout between frames;
///  - submitted: start() and submit(frame) / submit_tick(t) from another thread (the lockstep
///    simulator, which waits for processed() to catch up, so a run is deterministic).
/// The thread runs below the cycle (niceness + nice_increment) and may not allocate after start
/// (nothing in it does; the rt test checks the cycle side).

#include <dualarm/control/skeleton.hpp>
#include <dualarm/control/spsc_ring.hpp>
#include <dualarm/vision/gestures.hpp>

#include <atomic>
#include <cstdint>
#include <thread>

namespace dualarm::vision {

/// What the operator thread tells the cycle.
struct OperatorCommand {
  std::int64_t t_ns = 0;       ///< capture time of the frame (or the tick) [ns]
  std::uint32_t sequence = 0;  ///< the frame's sequence (ticks repeat the last one)
  control::OperatorEvent event = control::OperatorEvent::kNone;
  bool tracked = false;
  HandsPose hands{};  ///< smoothed; valid only while tracked
};

using OperatorQueue = control::SpscRing<OperatorCommand, 64>;

struct OperatorPipelineParams {
  GestureParams gestures{};
  double filter_min_cutoff_hz = 1.0;  ///< 1 Euro filter of the hands pose
  double filter_beta = 2.0;
  std::int64_t poll_ns = 2'000'000;  ///< live mode: source poll period [ns]
  int nice_increment = 5;            ///< below the cycle (best effort)
};

struct OperatorPipelineStats {
  std::uint64_t frames = 0;      ///< frames processed
  std::uint64_t ticks = 0;       ///< frame-less updates processed
  std::uint64_t pushed = 0;      ///< commands queued
  std::uint64_t queue_full = 0;  ///< commands dropped: the cycle did not keep up
  std::uint64_t input_full = 0;  ///< submitted frames dropped (submitted mode)
};

class OperatorPipeline {
 public:
  explicit OperatorPipeline(const OperatorPipelineParams& params = {});
  ~OperatorPipeline();  ///< stops and joins
  OperatorPipeline(const OperatorPipeline&) = delete;
  OperatorPipeline& operator=(const OperatorPipeline&) = delete;

  /// Starts the thread polling `source` (live). @throws std::system_error.
  void start(control::SkeletonSource& source);
  /// Starts the thread on submitted frames. @throws std::system_error.
  void start();
  void stop();

  /// Submitted mode, from one producer thread. @return false if the input queue was full.
  bool submit(const control::SkeletonFrame& frame) noexcept;
  bool submit_tick(std::int64_t t_ns) noexcept;
  /// Items (frames and ticks) processed so far.
  std::uint64_t processed() const noexcept { return processed_.load(std::memory_order_acquire); }

  /// The processing of one frame or tick, as the thread does it (tests; not while running).
  OperatorCommand process(const control::SkeletonFrame& frame) noexcept;
  /// @return true if the tick changed something worth a command (tracking lost or regained).
  bool process_tick(std::int64_t t_ns, OperatorCommand& out) noexcept;

  OperatorQueue& commands() noexcept { return out_; }
  OperatorPipelineStats stats() const noexcept;
  const GestureRecognizer& recognizer() const noexcept { return gestures_; }

 private:
  struct Input {
    control::SkeletonFrame frame{};
    bool tick = false;
    std::int64_t t_ns = 0;
  };
  void run_live(control::SkeletonSource* source);
  void run_submitted();
  void push(const OperatorCommand& c) noexcept;
  void lower_priority() const noexcept;

  OperatorPipelineParams params_;
  GestureRecognizer gestures_;
  HandsFilter filter_;
  std::uint32_t last_sequence_ = 0;
  OperatorQueue out_;
  control::SpscRing<Input, 64> in_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> processed_{0};
  std::atomic<std::uint64_t> frames_{0}, ticks_{0}, pushed_{0}, queue_full_{0}, input_full_{0};
  std::thread thread_;
};

}  // namespace dualarm::vision
