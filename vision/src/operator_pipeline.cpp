#include <dualarm/vision/operator_pipeline.hpp>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

namespace dualarm::vision {

namespace {

std::int64_t now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_ns(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  ::nanosleep(&ts, nullptr);
}

}  // namespace

OperatorPipeline::OperatorPipeline(const OperatorPipelineParams& params)
    : params_(params), gestures_(params.gestures), filter_(params.filter_min_cutoff_hz, params.filter_beta) {}

OperatorPipeline::~OperatorPipeline() { stop(); }

void OperatorPipeline::start(control::SkeletonSource& source) {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this, &source] { run_live(&source); });
}

void OperatorPipeline::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] { run_submitted(); });
}

void OperatorPipeline::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

bool OperatorPipeline::submit(const control::SkeletonFrame& frame) noexcept {
  Input in;
  in.frame = frame;
  in.t_ns = frame.t_capture_ns;
  if (in_.try_push(in)) return true;
  input_full_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

bool OperatorPipeline::submit_tick(std::int64_t t_ns) noexcept {
  Input in;
  in.tick = true;
  in.t_ns = t_ns;
  if (in_.try_push(in)) return true;
  input_full_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

void OperatorPipeline::push(const OperatorCommand& c) noexcept {
  if (out_.try_push(c)) pushed_.fetch_add(1, std::memory_order_relaxed);
  else queue_full_.fetch_add(1, std::memory_order_relaxed);
}

OperatorCommand OperatorPipeline::process(const control::SkeletonFrame& frame) noexcept {
  const GestureUpdate u = gestures_.update(frame);
  OperatorCommand c;
  c.t_ns = frame.t_capture_ns;
  c.sequence = frame.sequence;
  last_sequence_ = frame.sequence;
  c.event = u.event;
  c.tracked = u.tracked;
  if (u.tracked) {
    const HandsPose raw = hands_pose(frame, gestures_.params().min_confidence);
    c.hands = raw.valid ? filter_.filter(raw) : raw;
  } else {
    filter_.reset();
  }
  frames_.fetch_add(1, std::memory_order_relaxed);
  return c;
}

bool OperatorPipeline::process_tick(std::int64_t t_ns, OperatorCommand& c) noexcept {
  const GestureUpdate u = gestures_.tick(t_ns);
  c = OperatorCommand{};
  c.t_ns = t_ns;
  c.sequence = last_sequence_;
  c.tracked = u.tracked;
  if (!u.tracked) filter_.reset();
  c.hands.valid = false;
  ticks_.fetch_add(1, std::memory_order_relaxed);
  // Only a change is worth a command: the cycle keeps the last hands pose otherwise.
  return u.tracking_changed;
}

void OperatorPipeline::lower_priority() const noexcept {
  if (params_.nice_increment <= 0) return;
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  const int base = ::getpriority(PRIO_PROCESS, tid);
  (void)::setpriority(PRIO_PROCESS, tid, base + params_.nice_increment);
}

void OperatorPipeline::run_submitted() {
  lower_priority();
  Input in;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (!in_.try_pop(in)) {
      sleep_ns(100'000);
      continue;
    }
    if (in.tick) {
      OperatorCommand c;
      if (process_tick(in.t_ns, c)) push(c);
    } else {
      push(process(in.frame));
    }
    processed_.fetch_add(1, std::memory_order_release);
  }
}

void OperatorPipeline::run_live(control::SkeletonSource* source) {
  lower_priority();
  control::SkeletonFrame frame;
  std::int64_t next = now_ns();
  while (!stop_.load(std::memory_order_relaxed)) {
    if (source->read(frame) == control::LinkStatus::kOk) {
      push(process(frame));
    } else {
      OperatorCommand c;
      if (process_tick(now_ns(), c)) push(c);
    }
    processed_.fetch_add(1, std::memory_order_release);
    next += params_.poll_ns;
    const std::int64_t wait = next - now_ns();
    if (wait > 0) sleep_ns(wait);
    else next = now_ns();
  }
}

OperatorPipelineStats OperatorPipeline::stats() const noexcept {
  OperatorPipelineStats s;
  s.frames = frames_.load(std::memory_order_relaxed);
  s.ticks = ticks_.load(std::memory_order_relaxed);
  s.pushed = pushed_.load(std::memory_order_relaxed);
  s.queue_full = queue_full_.load(std::memory_order_relaxed);
  s.input_full = input_full_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace dualarm::vision
