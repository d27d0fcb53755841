#include <dualarm/hostsim/periodic_thread.hpp>

#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <ctime>

namespace dualarm::hostsim {

namespace {
std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}
void sleep_until(std::int64_t t_ns) noexcept {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000LL), static_cast<long>(t_ns % 1'000'000'000LL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}
}  // namespace

PeriodicThread::PeriodicThread(std::function<void(std::uint64_t)> tick, double period_s)
    : tick_(std::move(tick)), period_ns_(static_cast<std::int64_t>(period_s * 1e9)) {}

PeriodicThread::~PeriodicThread() { stop(); }

void PeriodicThread::start(int fifo_priority) {
  if (thread_.joinable()) return;
  run_.store(true, std::memory_order_release);
  thread_ = std::thread([this] {
    std::int64_t deadline = now_ns();
    std::uint64_t n = 0;
    while (run_.load(std::memory_order_acquire)) {
      tick_(n++);
      ticks_.store(n, std::memory_order_release);
      deadline += period_ns_;
      if (now_ns() > deadline) late_.fetch_add(1, std::memory_order_relaxed);
      else sleep_until(deadline);
    }
  });
  if (fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = fifo_priority;
    (void)pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &sp);
  }
}

void PeriodicThread::stop() {
  run_.store(false, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

}  // namespace dualarm::hostsim
