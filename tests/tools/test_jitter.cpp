// The jitter loop of `dualarm jitter` (tools/jitter.hpp): one payload call per cycle, every
// histogram filled, an impossible real-time request refused before running, options validated.
#include <dualarm/tools/jitter.hpp>

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace dualarm::tools {
namespace {

constexpr std::int64_t kMs = 1'000'000;

class CountingPayload final : public sim::CyclePayload {
 public:
  void run_once() noexcept override { ++calls; }
  std::uint64_t calls = 0;
};

TEST(RunJitter, CallsThePayloadOncePerCycleAndFillsEveryHistogram) {
  JitterOptions options;
  options.period_ns = 1 * kMs;
  options.duration_s = 0.05;
  options.realtime.lock_memory = false;
  options.realtime.cpu_dma_latency_us = -1;
  ASSERT_TRUE(validate_jitter_options(options).empty());
  CountingPayload payload;
  const JitterReport r = run_jitter(options, payload);
  ASSERT_NE(r.stats, nullptr);
  EXPECT_FALSE(r.refused);
  EXPECT_GT(r.cycles, 0u);
  EXPECT_EQ(payload.calls, r.cycles);
  EXPECT_EQ(r.stats->wake.count(), r.cycles);
  EXPECT_EQ(r.stats->compute.count(), r.cycles);
  EXPECT_EQ(r.stats->period.count(), r.cycles - 1);  // the first wake has no previous wake
  // Deadlines 1..50 ms after start: each is either a cycle or a miss (a skip may jump past the
  // end, so only >= in general).
  EXPECT_LE(r.cycles, 50u);
  EXPECT_GE(r.cycles + r.skipped, 50u);
  if (r.skipped == 0) {
    EXPECT_EQ(r.cycles, 50u);
  }
  EXPECT_EQ(r.stats->misses, r.skipped + r.stats->late);
  EXPECT_LE(r.stats->late, r.cycles);
  EXPECT_GE(r.stats->wake.min_ns(), 0);
}

TEST(RunJitter, EnforceWithAnImpossibleCpuRefusesWithoutRunning) {
  JitterOptions options;
  options.period_ns = 1 * kMs;
  options.duration_s = 1.0;
  options.realtime.policy = firmware::RealtimePolicy::kEnforce;
  options.realtime.lock_memory = false;
  options.realtime.cpu_dma_latency_us = -1;
  options.realtime.cpu = 999;
  CountingPayload payload;
  const JitterReport r = run_jitter(options, payload);
  EXPECT_TRUE(r.refused);
  EXPECT_EQ(payload.calls, 0u);
  EXPECT_EQ(r.cycles, 0u);
  EXPECT_NE(r.realtime.first_failure().find("cpu_affinity"), std::string::npos);
}

TEST(RunJitter, ValidationNamesTheField) {
  JitterOptions options;
  options.period_ns = 0;
  EXPECT_NE(validate_jitter_options(options).find("--period-us"), std::string::npos);
  options.period_ns = 1 * kMs;
  options.duration_s = -1.0;
  EXPECT_NE(validate_jitter_options(options).find("--duration-s"), std::string::npos);
  options.duration_s = 1.0;
  options.realtime.priority = 100;
  EXPECT_NE(validate_jitter_options(options).find("--priority"), std::string::npos);
  options.realtime.priority = 80;
  options.realtime.cpu = -2;
  EXPECT_NE(validate_jitter_options(options).find("--cpu"), std::string::npos);
  options.realtime.cpu = 1;
  EXPECT_TRUE(validate_jitter_options(options).empty());
}

}  // namespace
}  // namespace dualarm::tools
