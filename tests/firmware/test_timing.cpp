// The executive's timing layer: histogram statistics, the periodic timer's missed-deadline
// accounting, cyclictest's histogram layout, and the real-time set-up report.
// No assertion here depends on how fast this (shared, loaded) machine is: counts and ordering
// only, and the one scenario that needs a time window checks that it got it and retries if not.

#include <dualarm/firmware/realtime.hpp>
#include <dualarm/firmware/timing.hpp>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <time.h>

#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace dualarm::firmware {
namespace {

constexpr std::int64_t kUs = 1000;
constexpr std::int64_t kMs = 1000 * kUs;

void sleep_until_ns(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

// ---- LatencyHistogram -------------------------------------------------------------------------

TEST(LatencyHistogram, EmptyIsAllZero) {
  auto h = std::make_unique<LatencyHistogram>();
  EXPECT_EQ(h->count(), 0u);
  EXPECT_EQ(h->overflows(), 0u);
  EXPECT_EQ(h->min_ns(), 0);
  EXPECT_EQ(h->max_ns(), 0);
  EXPECT_EQ(h->mean_ns(), 0.0);
  EXPECT_EQ(h->percentile_us(50), 0.0);
  EXPECT_EQ(h->last_nonempty_bin(), -1);
}

TEST(LatencyHistogram, BinsTruncateToWholeMicroseconds) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(0);
  h->add(999);    // bin 0
  h->add(1000);   // bin 1
  h->add(1999);   // bin 1
  h->add(12345);  // bin 12
  EXPECT_EQ(h->bin(0), 2u);
  EXPECT_EQ(h->bin(1), 2u);
  EXPECT_EQ(h->bin(12), 1u);
  EXPECT_EQ(h->bin(11), 0u);
  EXPECT_EQ(h->bin(-1), 0u);
  EXPECT_EQ(h->bin(LatencyHistogram::kBins), 0u);
  EXPECT_EQ(h->last_nonempty_bin(), 12);
  EXPECT_EQ(h->count(), 5u);
}

TEST(LatencyHistogram, MinMaxMeanAreExactNotBinned) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(1500);
  h->add(2700);
  h->add(1100);
  EXPECT_EQ(h->min_ns(), 1100);
  EXPECT_EQ(h->max_ns(), 2700);
  EXPECT_DOUBLE_EQ(h->mean_ns(), (1500.0 + 2700.0 + 1100.0) / 3.0);
}

TEST(LatencyHistogram, NegativeClampsToBinZeroButMinStaysExact) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(-5000);
  h->add(3000);
  EXPECT_EQ(h->bin(0), 1u);
  EXPECT_EQ(h->bin(3), 1u);
  EXPECT_EQ(h->min_ns(), -5000);
  EXPECT_EQ(h->overflows(), 0u);
}

TEST(LatencyHistogram, OverflowCountsButIsNotBinned) {
  auto h = std::make_unique<LatencyHistogram>();
  const std::int64_t edge = std::int64_t{LatencyHistogram::kBins} * kUs;
  h->add(edge - 1);  // last bin
  h->add(edge);      // overflow
  h->add(5 * edge);  // overflow
  EXPECT_EQ(h->bin(LatencyHistogram::kBins - 1), 1u);
  EXPECT_EQ(h->overflows(), 2u);
  EXPECT_EQ(h->count(), 3u);
  EXPECT_EQ(h->max_ns(), 5 * edge);
  ASSERT_EQ(h->outlier_count(), 2);
  EXPECT_EQ(h->outlier_index(0), 1u);  // 0-based sample indices, as cyclictest prints them
  EXPECT_EQ(h->outlier_index(1), 2u);
  std::uint64_t binned = 0;
  for (int i = 0; i < LatencyHistogram::kBins; ++i) {
    binned += h->bin(i);
  }
  EXPECT_EQ(binned + h->overflows(), h->count());
}

TEST(LatencyHistogram, PercentilesAreUpperBinEdgesOfTheRankedSample) {
  auto h = std::make_unique<LatencyHistogram>();
  // 1000 samples: sample k (1-based) lies in bin k - 1, i.e. [k - 1, k) us.
  for (int k = 1; k <= 1000; ++k) {
    h->add(std::int64_t{k - 1} * kUs + 500);
  }
  EXPECT_DOUBLE_EQ(h->percentile_us(50), 500.0);    // rank 500 -> bin 499 -> upper edge 500
  EXPECT_DOUBLE_EQ(h->percentile_us(99), 990.0);    // rank 990
  EXPECT_DOUBLE_EQ(h->percentile_us(99.9), 999.0);  // rank 999, not 1000 (rounding)
  EXPECT_DOUBLE_EQ(h->percentile_us(100), 1000.0);
  EXPECT_DOUBLE_EQ(h->percentile_us(0), 1.0);       // rank 1
  EXPECT_DOUBLE_EQ(h->percentile_us(-3), 1.0);      // clamped
  EXPECT_DOUBLE_EQ(h->percentile_us(250), 1000.0);  // clamped
}

TEST(LatencyHistogram, PercentileIsMonotoneAndSkewedDataLandsRight) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int i = 0; i < 990; ++i) {
    h->add(10 * kUs + 300);  // bin 10
  }
  for (int i = 0; i < 10; ++i) {
    h->add(200 * kUs);  // bin 200
  }
  EXPECT_DOUBLE_EQ(h->percentile_us(50), 11.0);
  EXPECT_DOUBLE_EQ(h->percentile_us(99), 11.0);     // rank 990 is the last of bin 10
  EXPECT_DOUBLE_EQ(h->percentile_us(99.1), 201.0);  // rank 991
  double previous = 0.0;
  for (double p = 0.0; p <= 100.0; p += 0.5) {
    const double v = h->percentile_us(p);
    EXPECT_GE(v, previous) << "p=" << p;
    previous = v;
  }
}

TEST(LatencyHistogram, PercentileInOverflowReturnsExactMax) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(5 * kUs);
  h->add(std::int64_t{LatencyHistogram::kBins} * kUs + 123'456);
  EXPECT_DOUBLE_EQ(h->percentile_us(50), 6.0);
  EXPECT_DOUBLE_EQ(h->percentile_us(100), static_cast<double>(h->max_ns()) / 1000.0);
}

TEST(LatencyHistogram, ResetEmpties) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(3 * kUs);
  h->add(std::int64_t{LatencyHistogram::kBins} * kUs);
  h->reset();
  EXPECT_EQ(h->count(), 0u);
  EXPECT_EQ(h->overflows(), 0u);
  EXPECT_EQ(h->bin(3), 0u);
  EXPECT_EQ(h->outlier_count(), 0);
  h->add(7 * kUs);
  EXPECT_EQ(h->min_ns(), 7 * kUs);
  EXPECT_EQ(h->max_ns(), 7 * kUs);
}

// ---- schedule arithmetic (pure) ---------------------------------------------------------------

TEST(SkipPassedDeadlines, CountsEveryGridDeadlineAtOrBeforeNow) {
  constexpr std::int64_t p = 1000;
  static_assert(skip_passed_deadlines(5000, 4999, p).skipped == 0);
  static_assert(skip_passed_deadlines(5000, 4999, p).next_deadline_ns == 5000);
  static_assert(skip_passed_deadlines(5000, 5000, p).skipped == 1);  // at the deadline: passed
  static_assert(skip_passed_deadlines(5000, 5000, p).next_deadline_ns == 6000);
  // Entered 3.5 periods after the previous deadline 4000, i.e. 2.5 after the pending 5000:
  // 5000, 6000, 7000 passed without a cycle, the schedule resumes at 8000.
  static_assert(skip_passed_deadlines(5000, 7500, p).skipped == 3);
  static_assert(skip_passed_deadlines(5000, 7500, p).next_deadline_ns == 8000);
  static_assert(skip_passed_deadlines(5000, 7999, p).skipped == 3);
  static_assert(skip_passed_deadlines(5000, 8000, p).skipped == 4);
  SUCCEED();
}

// ---- PeriodicTimer ----------------------------------------------------------------------------

TEST(PeriodicTimer, NeverWakesBeforeTheDeadlineAndStaysOnTheGrid) {
  constexpr std::int64_t period = 1 * kMs;
  PeriodicTimer timer(period);
  EXPECT_EQ(timer.period_ns(), period);
  const std::int64_t before_start = monotonic_now_ns();
  timer.start();
  std::int64_t origin = 0;
  std::int64_t previous_deadline = 0;
  std::uint64_t missed_sum = 0;
  for (std::uint64_t i = 0; i < 50; ++i) {
    const CycleTiming t = timer.wait_next();
    EXPECT_EQ(t.index, i);
    EXPECT_GE(t.wake_latency_ns, 0);  // TIMER_ABSTIME never returns early
    EXPECT_GT(t.period_ns, 0);
    if (i == 0) {
      origin = timer.start_ns() + period;  // the first deadline
      EXPECT_GE(origin, before_start + period);
    } else {
      EXPECT_GT(t.deadline_ns, previous_deadline);
    }
    missed_sum += t.missed;
    // Every wake or skip consumes exactly one grid deadline.
    EXPECT_EQ(t.deadline_ns, origin + static_cast<std::int64_t>(i + missed_sum) * period)
        << "deadline " << i << " left the grid";
    previous_deadline = t.deadline_ns;
  }
  EXPECT_EQ(timer.missed_total(), missed_sum);
}

// Overrun by 3.5 periods: the three deadlines that passed are counted, the schedule resumes on
// the grid. The overrun must end before the fourth deadline; on a very loaded machine this
// thread may wake too late for that, in which case the attempt is discarded and retried.
TEST(PeriodicTimer, OverrunOfThreeAndAHalfPeriodsCountsThreeMissesAndResumes) {
  constexpr std::int64_t period = 1 * kMs;
  int conclusive = 0;
  for (int attempt = 0; attempt < 20 && conclusive == 0; ++attempt) {
    PeriodicTimer timer(period);
    timer.start();
    std::vector<CycleTiming> wakes;
    std::int64_t entry_after_overrun = 0;
    std::int64_t overrun_deadline = 0;
    for (int cycle = 0; cycle < 8; ++cycle) {
      wakes.push_back(timer.wait_next());
      if (cycle == 2) {
        overrun_deadline = wakes.back().deadline_ns;
        sleep_until_ns(overrun_deadline + 3 * period + period / 2);  // the payload overruns
        entry_after_overrun = monotonic_now_ns();
      }
    }
    // Valid only if the overrun ended inside [D+3.5P, D+4P - margin).
    if (entry_after_overrun >= overrun_deadline + 4 * period - period / 5) {
      continue;
    }
    ++conclusive;
    EXPECT_EQ(wakes[3].missed, 3u);
    EXPECT_EQ(wakes[3].deadline_ns, overrun_deadline + 4 * period);  // resumes on the grid
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < wakes.size(); ++i) {
      sum += wakes[i].missed;
      if (i > 0) {
        EXPECT_EQ(wakes[i].deadline_ns,
                  wakes[i - 1].deadline_ns + static_cast<std::int64_t>(1 + wakes[i].missed) * period)
            << "wake " << i;
      }
    }
    EXPECT_EQ(timer.missed_total(), sum);
    EXPECT_GE(timer.missed_total(), 3u);
    // The cycles after the overrun keep being served (the loop did not stall or give up).
    EXPECT_EQ(wakes.back().index, 7u);
  }
  if (conclusive == 0) {
    GTEST_SKIP() << "machine too loaded: never came back from a 3.5 ms sleep within 0.3 ms";
  }
}

TEST(PeriodicTimer, StartResetsTheAccounting) {
  PeriodicTimer timer(1 * kMs);
  timer.start();
  (void)timer.wait_next();
  sleep_until_ns(monotonic_now_ns() + 5 * kMs);
  (void)timer.wait_next();
  EXPECT_GE(timer.missed_total(), 1u);
  timer.start();
  EXPECT_EQ(timer.missed_total(), 0u);
  EXPECT_EQ(timer.wait_next().index, 0u);
}

// ---- cyclictest layout ------------------------------------------------------------------------

struct ParsedHistogram {
  std::map<int, unsigned long long> bins;
  std::vector<int> bin_order;
  std::map<std::string, unsigned long long> trailer;
  bool header = false;
  bool thread_line = false;
  std::vector<std::string> unparsed;
};

ParsedHistogram parse_cyclictest(const std::string& text) {
  ParsedHistogram p;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    int us = 0;
    unsigned long long n = 0;
    char rest = 0;
    if (line.empty()) {
      continue;
    }
    if (line == "# Histogram") {
      p.header = true;
    } else if (line[0] != '#' && std::sscanf(line.c_str(), "%6d %llu%c", &us, &n, &rest) == 2) {
      EXPECT_EQ(line.size(), std::string("000000 000000").size()) << line;
      p.bins[us] = n;
      p.bin_order.push_back(us);
    } else if (line.rfind("# Thread 0:", 0) == 0) {
      p.thread_line = true;
    } else if (const auto colon = line.find(':'); line[0] == '#' && colon != std::string::npos &&
                                                  std::sscanf(line.c_str() + colon + 1, " %llu%c", &n, &rest) == 1) {
      p.trailer[line.substr(2, colon - 2)] = n;
    } else if (line != "# Histogram Overflow at cycle number:") {
      p.unparsed.push_back(line);
    }
  }
  return p;
}

std::string write_to_string(const LatencyHistogram& h, int max_us = -1) {
  std::FILE* f = std::tmpfile();
  EXPECT_NE(f, nullptr);
  if (max_us < 0) {
    write_cyclictest_histogram(f, h);
  } else {
    write_cyclictest_histogram(f, h, max_us);
  }
  std::rewind(f);
  std::string text;
  char buffer[4096];
  while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, f)) {
    text.append(buffer, n);
  }
  std::fclose(f);
  return text;
}

TEST(CyclictestLayout, ParsesBackAndBinsSumToCount) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int i = 0; i < 500; ++i) {
    h->add(std::int64_t{20 + (i * 7) % 40} * kUs + 250);  // bins 20..59
  }
  h->add(137 * kUs + 900);
  const std::string text = write_to_string(*h);
  const ParsedHistogram p = parse_cyclictest(text);
  EXPECT_TRUE(p.header);
  EXPECT_TRUE(p.thread_line);
  EXPECT_TRUE(p.unparsed.empty()) << p.unparsed.front();
  // Bins 0..137 in order, each exactly once, up to the last non-empty bin.
  ASSERT_EQ(p.bin_order.size(), 138u);
  for (int i = 0; i < 138; ++i) {
    EXPECT_EQ(p.bin_order[static_cast<std::size_t>(i)], i);
    EXPECT_EQ(p.bins.at(i), h->bin(i));
  }
  unsigned long long sum = 0;
  for (const auto& [us, n] : p.bins) {
    sum += n;
  }
  EXPECT_EQ(sum, h->count());
  EXPECT_EQ(p.trailer.at("Total"), h->count());
  EXPECT_EQ(p.trailer.at("Min Latencies"), 20u);
  EXPECT_EQ(p.trailer.at("Max Latencies"), 137u);
  EXPECT_EQ(p.trailer.at("Avg Latencies"), static_cast<unsigned long long>(h->mean_ns() / 1000.0));
  EXPECT_EQ(p.trailer.at("Histogram Overflows"), 0u);
  // Exact cyclictest formatting of the trailer.
  EXPECT_NE(text.find("\n# Total: 000000501\n"), std::string::npos);
  EXPECT_NE(text.find("\n# Max Latencies: 00137\n"), std::string::npos);
  EXPECT_NE(text.find("\n000137 000001\n"), std::string::npos);
}

TEST(CyclictestLayout, FixedRangeMatchesCyclictestDashH) {
  auto h = std::make_unique<LatencyHistogram>();
  h->add(3 * kUs);
  h->add(50 * kUs);
  h->add(120 * kUs);                                        // beyond -h 100: an overflow in this layout
  h->add(std::int64_t{LatencyHistogram::kBins} * kUs * 2);  // a true overflow
  const ParsedHistogram p = parse_cyclictest(write_to_string(*h, 100));
  ASSERT_EQ(p.bin_order.size(), 100u);  // every bin of [0, 100), like cyclictest -h 100
  EXPECT_EQ(p.bin_order.back(), 99);
  EXPECT_EQ(p.trailer.at("Total"), 2u);  // cyclictest's Total excludes overflows
  EXPECT_EQ(p.trailer.at("Histogram Overflows"), 2u);
  EXPECT_EQ(p.trailer.at("Total") + p.trailer.at("Histogram Overflows"), h->count());
}

TEST(CyclictestLayout, EmptyHistogramHasOnlyHeaderAndTrailer) {
  auto h = std::make_unique<LatencyHistogram>();
  const ParsedHistogram p = parse_cyclictest(write_to_string(*h));
  EXPECT_TRUE(p.bins.empty());
  EXPECT_EQ(p.trailer.at("Total"), 0u);
}

// ---- real-time set-up -------------------------------------------------------------------------

// Runs f on a fresh thread so SCHED_FIFO or affinity never sticks to the test's main thread.
template <class F>
RealtimeReport on_fresh_thread(F f) {
  RealtimeReport report;
  std::thread t([&] { report = f(); });
  t.join();
  return report;
}

const StepResult& step_of(const RealtimeReport& r, RealtimeStep step) {
  for (const StepResult& s : r.steps) {
    if (s.step == step) {
      return s;
    }
  }
  static const StepResult none{};
  ADD_FAILURE() << "step " << to_string(step) << " missing from the report";
  return none;
}

TEST(ApplyRealtime, NothingRequestedSkipsEveryStep) {
  RealtimeRequest request;
  request.lock_memory = false;
  request.prefault_stack_bytes = 0;
  const RealtimeReport r = on_fresh_thread([&] { return apply_realtime(request); });
  ASSERT_EQ(r.steps.size(), 5u);
  for (const StepResult& s : r.steps) {
    EXPECT_EQ(s.status, StepStatus::kSkipped) << to_string(s.step);
  }
  EXPECT_FALSE(r.any_failed());
  EXPECT_TRUE(r.first_failure().empty());
}

TEST(ApplyRealtime, WarnWithImpossibleCpuReportsFailureAndDoesNotRefuse) {
  RealtimeRequest request;
  request.policy = RealtimePolicy::kWarn;
  request.lock_memory = false;
  request.priority = 0;
  request.cpu = 999;
  const RealtimeReport r = on_fresh_thread([&] { return apply_realtime(request); });
  ASSERT_EQ(r.steps.size(), 5u);
  EXPECT_EQ(r.steps[0].step, RealtimeStep::kLockMemory);
  EXPECT_EQ(r.steps[4].step, RealtimeStep::kCpuAffinity);
  const StepResult& affinity = step_of(r, RealtimeStep::kCpuAffinity);
  EXPECT_EQ(affinity.status, StepStatus::kFailed);
  EXPECT_EQ(affinity.error, EINVAL);
  EXPECT_NE(affinity.detail.find("999"), std::string::npos) << affinity.detail;
  EXPECT_TRUE(r.any_failed());
  EXPECT_FALSE(r.refused());
  EXPECT_EQ(r.first_failure().rfind("cpu_affinity: ", 0), 0u) << r.first_failure();
  EXPECT_EQ(step_of(r, RealtimeStep::kPrefaultStack).status, StepStatus::kOk);
}

TEST(ApplyRealtime, WarnAttemptsEveryStepEvenAfterAFailure) {
  RealtimeRequest request;
  request.policy = RealtimePolicy::kWarn;
  request.lock_memory = false;
  request.cpu_dma_latency_us = -1;
  request.priority = 150;  // out of range: EINVAL from pthread_setschedparam
  request.cpu = 0;         // exists on every machine
  const RealtimeReport r = on_fresh_thread([&] { return apply_realtime(request); });
  EXPECT_EQ(step_of(r, RealtimeStep::kSchedFifo).status, StepStatus::kFailed);
  EXPECT_EQ(step_of(r, RealtimeStep::kSchedFifo).error, EINVAL);
  EXPECT_EQ(step_of(r, RealtimeStep::kCpuAffinity).status, StepStatus::kOk);
  EXPECT_FALSE(r.refused());
}

TEST(ApplyRealtime, EnforceRefusesAndStopsAtTheFirstFailure) {
  RealtimeRequest request;
  request.policy = RealtimePolicy::kEnforce;
  request.lock_memory = false;
  request.priority = 150;
  request.cpu = 0;
  const RealtimeReport r = on_fresh_thread([&] { return apply_realtime(request); });
  EXPECT_TRUE(r.refused());
  EXPECT_EQ(step_of(r, RealtimeStep::kSchedFifo).status, StepStatus::kFailed);
  const StepResult& affinity = step_of(r, RealtimeStep::kCpuAffinity);
  EXPECT_EQ(affinity.status, StepStatus::kSkipped);
  EXPECT_NE(affinity.detail.find("not attempted"), std::string::npos);
  EXPECT_EQ(r.first_failure().rfind("sched_fifo: ", 0), 0u) << r.first_failure();
}

TEST(ApplyRealtime, FullRequestUnderWarnAlwaysReturnsAReport) {
  // Whatever this machine allows (root or not), kWarn never refuses.
  RealtimeRequest request;
  request.policy = RealtimePolicy::kWarn;
  request.lock_memory = true;
  request.cpu_dma_latency_us = 0;
  request.priority = 10;
  request.cpu = 999;
  const RealtimeReport r = on_fresh_thread([&] { return apply_realtime(request); });
  munlockall();
  ASSERT_EQ(r.steps.size(), 5u);
  EXPECT_FALSE(r.refused());
  EXPECT_EQ(step_of(r, RealtimeStep::kCpuAffinity).status, StepStatus::kFailed);
  for (const StepResult& s : r.steps) {
    EXPECT_NE(s.status, StepStatus::kSkipped) << to_string(s.step);
    EXPECT_FALSE(s.detail.empty()) << to_string(s.step);
    EXPECT_EQ(s.status == StepStatus::kFailed, s.error != 0) << to_string(s.step);
  }
}

}  // namespace
}  // namespace dualarm::firmware
