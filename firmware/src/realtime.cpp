#include <dualarm/firmware/realtime.hpp>

#include <alloca.h>
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <exception>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

namespace dualarm::firmware {
namespace {

std::string errno_text(int error) { return std::system_category().message(error); }

StepResult ok(RealtimeStep step, std::string detail) { return StepResult{step, StepStatus::kOk, 0, std::move(detail)}; }

StepResult failed(RealtimeStep step, int error, const std::string& what) {
  return StepResult{step, StepStatus::kFailed, error, errno_text(error) + " (" + what + ")"};
}

StepResult skipped(RealtimeStep step, std::string why) {
  return StepResult{step, StepStatus::kSkipped, 0, std::move(why)};
}

// noinline so the alloca'd region lies below the caller's frame, i.e. where the loop's frames
// will grow into.
[[gnu::noinline]] void touch_stack(std::size_t bytes) {
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE) > 0 ? sysconf(_SC_PAGESIZE) : 4096);
  auto* region = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += page) {
    region[i] = 0;
  }
  region[bytes - 1] = 0;
}

}  // namespace

CpuDmaLatencyHold::CpuDmaLatencyHold(CpuDmaLatencyHold&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

CpuDmaLatencyHold& CpuDmaLatencyHold::operator=(CpuDmaLatencyHold&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

CpuDmaLatencyHold::~CpuDmaLatencyHold() { release(); }

void CpuDmaLatencyHold::release() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

bool RealtimeReport::any_failed() const noexcept {
  for (const StepResult& s : steps) {
    if (s.status == StepStatus::kFailed) {
      return true;
    }
  }
  return false;
}

bool RealtimeReport::refused() const noexcept { return policy == RealtimePolicy::kEnforce && any_failed(); }

std::string RealtimeReport::first_failure() const {
  for (const StepResult& s : steps) {
    if (s.status == StepStatus::kFailed) {
      return std::string(to_string(s.step)) + ": " + s.detail;
    }
  }
  return {};
}

const char* to_string(RealtimeStep step) noexcept {
  switch (step) {
    case RealtimeStep::kLockMemory: return "lock_memory";
    case RealtimeStep::kPrefaultStack: return "prefault_stack";
    case RealtimeStep::kCpuDmaLatency: return "cpu_dma_latency";
    case RealtimeStep::kSchedFifo: return "sched_fifo";
    case RealtimeStep::kCpuAffinity: return "cpu_affinity";
  }
  return "unknown";
}

const char* to_string(StepStatus status) noexcept {
  switch (status) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kFailed: return "failed";
    case StepStatus::kSkipped: return "skipped";
  }
  return "unknown";
}

const char* to_string(RealtimePolicy policy) noexcept {
  return policy == RealtimePolicy::kEnforce ? "enforce" : "warn";
}

StepResult lock_memory() {
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    return failed(RealtimeStep::kLockMemory, errno, "mlockall(MCL_CURRENT|MCL_FUTURE)");
  }
  return ok(RealtimeStep::kLockMemory, "mlockall(MCL_CURRENT|MCL_FUTURE)");
}

StepResult prefault_stack(std::size_t bytes) {
  if (bytes == 0) {
    return skipped(RealtimeStep::kPrefaultStack, "0 bytes requested");
  }
  // Refuse sizes that would run into the guard page rather than crash.
  pthread_attr_t attr;
  std::size_t stack_size = 0;
  if (pthread_getattr_np(pthread_self(), &attr) == 0) {
    void* addr = nullptr;
    (void)pthread_attr_getstack(&attr, &addr, &stack_size);
    pthread_attr_destroy(&attr);
  }
  const std::string what = std::to_string(bytes / 1024) + " KiB";
  if (stack_size != 0 && bytes > stack_size / 2) {
    return failed(RealtimeStep::kPrefaultStack, EINVAL,
                  what + " requested, stack is " + std::to_string(stack_size / 1024) + " KiB");
  }
  touch_stack(bytes);
  return ok(RealtimeStep::kPrefaultStack, what);
}

StepResult request_cpu_dma_latency(int latency_us, CpuDmaLatencyHold& hold) {
  const std::string what = "/dev/cpu_dma_latency = " + std::to_string(latency_us) + " us";
  if (latency_us < 0) {
    return failed(RealtimeStep::kCpuDmaLatency, EINVAL, what);
  }
  const int fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    return failed(RealtimeStep::kCpuDmaLatency, errno, what);
  }
  const auto value = static_cast<std::int32_t>(latency_us);
  if (::write(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    const int error = errno != 0 ? errno : EIO;
    ::close(fd);
    return failed(RealtimeStep::kCpuDmaLatency, error, what);
  }
  hold = CpuDmaLatencyHold(fd);
  return ok(RealtimeStep::kCpuDmaLatency, what);
}

StepResult configure_sched_fifo(int priority) {
  const std::string what = "SCHED_FIFO priority " + std::to_string(priority);
  sched_param param{};
  param.sched_priority = priority;
  // pthread_* return the error code instead of setting errno.
  const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (error != 0) {
    return failed(RealtimeStep::kSchedFifo, error, what);
  }
  return ok(RealtimeStep::kSchedFifo, what);
}

StepResult set_thread_affinity(int cpu) {
  const std::string what = "CPU " + std::to_string(cpu);
  if (cpu < 0 || cpu >= CPU_SETSIZE) {
    return failed(RealtimeStep::kCpuAffinity, EINVAL, what);
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  const int error = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (error != 0) {
    return failed(RealtimeStep::kCpuAffinity, error, what);
  }
  return ok(RealtimeStep::kCpuAffinity, what);
}

RealtimeReport apply_realtime(const RealtimeRequest& request) {
  RealtimeReport report;
  report.policy = request.policy;
  report.steps.reserve(5);

  const auto run = [&](RealtimeStep step, bool wanted, const char* off_reason, auto&& action) {
    if (!wanted) {
      report.steps.push_back(skipped(step, off_reason));
    } else if (report.refused()) {
      report.steps.push_back(skipped(step, "not attempted: an earlier step failed under enforce"));
    } else {
      report.steps.push_back(action());
    }
  };

  run(RealtimeStep::kLockMemory, request.lock_memory, "not requested", [] { return lock_memory(); });
  run(RealtimeStep::kPrefaultStack, request.prefault_stack_bytes > 0, "not requested",
      [&] { return prefault_stack(request.prefault_stack_bytes); });
  run(RealtimeStep::kCpuDmaLatency, request.cpu_dma_latency_us >= 0, "not requested",
      [&] { return request_cpu_dma_latency(request.cpu_dma_latency_us, report.dma_latency); });
  run(RealtimeStep::kSchedFifo, request.priority != 0, "no priority given (SCHED_OTHER kept)",
      [&] { return configure_sched_fifo(request.priority); });
  run(RealtimeStep::kCpuAffinity, request.cpu != -1, "no CPU given (affinity unchanged)",
      [&] { return set_thread_affinity(request.cpu); });
  return report;
}

void run_on_cycle_thread(const RealtimeRequest& request, const std::function<void(const RealtimeReport&)>& body) {
  std::exception_ptr error;
  std::thread t([&] {
    try {
      const RealtimeReport report = apply_realtime(request);
      body(report);
    } catch (...) {
      error = std::current_exception();
    }
  });
  t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace dualarm::firmware
