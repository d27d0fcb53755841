// The operator's skeleton sources are real-time safe: UdpSkeletonSource::read() (draining real
// datagrams from a loopback tracker, valid ones and broken ones of every kind it counts) and
// SimulatedOperator::advance_to() / read() (and ReplayedOperator's) over many cycles make no heap
// allocation, no free and take no mutex on the calling thread. STYLE.md sec. 4; the interposer is
// tests/rt/alloc_interposer.cpp.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/skeleton_layouts.hpp>
#include <dualarm/drivers/skeleton_link.hpp>
#include <dualarm/drivers/udp.hpp>
#include <dualarm/hostsim/simulated_operator.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>

namespace dualarm::rt_test {
namespace {

using control::LinkStatus;
using control::SkeletonFrame;

std::string describe(const AllocationCounts& c) {
  std::string s = "{malloc ";
  s.append(std::to_string(c.malloc_calls)).append(", free ").append(std::to_string(c.free_calls));
  s.append(", new ").append(std::to_string(c.new_calls)).append(", delete ").append(std::to_string(c.delete_calls));
  s.append(", mutex ").append(std::to_string(c.mutex_locks)).append("}");
  return s;
}

struct Tally {
  std::uint64_t ok = 0, no_data = 0, lost = 0;
};

// One round: the tracker sends a valid frame, and every fourth round also a broken one (bad CRC,
// stale, out of order or from another body), then the link reads.
struct LinkRig {
  drivers::UdpSocket tracker{drivers::UdpEndpoint{0x7F000001U, 0}};
  drivers::UdpSkeletonSource link{[this] {
    drivers::SkeletonLinkConfig c;
    c.local = {0x7F000001U, 0};
    c.source = tracker.local();
    return c;
  }()};
  std::array<std::uint8_t, drivers::kSkeletonMaxDatagramSize> buf{};
  SkeletonFrame canonical{};
  std::uint32_t seq = 0;

  void send(std::uint32_t s, std::int64_t age_ns, std::uint32_t body, bool corrupt) noexcept {
    const std::int64_t now = drivers::monotonic_ns();
    canonical.sequence = s;
    canonical.body_id = body;
    canonical.t_capture_ns = now - age_ns;
    drivers::SkeletonDatagram d;
    (void)drivers::canonical_to_skeleton(
        canonical, s % 2 == 0 ? drivers::SkeletonJointSet::kKinectV2 : drivers::SkeletonJointSet::kMediaPipePose, d);
    d.send_ns = now;
    std::size_t n = 0;
    if (drivers::encode_skeleton(d, buf, n) != drivers::SkeletonStatus::kOk) return;
    if (corrupt) buf[40] ^= 0x01;
    (void)tracker.send_to(std::span<const std::uint8_t>(buf.data(), n), link.local());
  }

  // Loopback delivery is immediate in practice; a short busy wait (no syscall that allocates)
  // makes sure the datagrams are queued before the read.
  static void spin_until_delivered() noexcept {
    const std::int64_t until = drivers::monotonic_ns() + 200'000;
    while (drivers::monotonic_ns() < until) {
    }
  }

  Tally run(int rounds) noexcept {
    Tally t;
    for (int r = 0; r < rounds; ++r) {
      ++seq;
      send(seq, 20'000'000, 1, false);
      switch (r % 16) {
        case 3: send(seq + 1, 20'000'000, 1, true); break;    // bad CRC
        case 7: send(seq + 1, 400'000'000, 1, false); break;  // stale
        case 11: send(seq - 5, 20'000'000, 1, false); break;  // out of order
        case 15: send(seq + 1, 20'000'000, 2, false); break;  // another body
        default: break;
      }
      spin_until_delivered();
      SkeletonFrame f;
      switch (link.read(f)) {
        case LinkStatus::kOk: ++t.ok; break;
        case LinkStatus::kLost: ++t.lost; break;
        default: ++t.no_data; break;
      }
    }
    return t;
  }
};

TEST(ZeroAllocSkeleton, UdpSkeletonSourceRead) {
  LinkRig rig;
  for (std::size_t j = 0; j < rig.canonical.p_KJ_K.size(); ++j) {
    rig.canonical.p_KJ_K[j] = control::Vector3d(0.01 * static_cast<double>(j), 1.0, 2.4);
    rig.canonical.confidence[j] = 1.0;
  }
  (void)rig.run(64);  // warm-up: first touches of every path
  reset_first_event();
  constexpr int kRounds = 3000;
  Tally t;
  AllocationCounts c;
  {
    ScopedAllocationTracking tracking;
    t = rig.run(kRounds);
    c = tracking.stop();
  }
  EXPECT_TRUE(c.clean()) << "UdpSkeletonSource::read: " << describe(c);
  if (!c.clean()) print_first_event(stderr);
  // It did the work: frames accepted, and every kind of rejection seen.
  EXPECT_GT(t.ok, static_cast<std::uint64_t>(kRounds) / 2);
  const drivers::SkeletonLinkCounters& k = rig.link.counters();
  EXPECT_GT(k.malformed[static_cast<std::size_t>(drivers::SkeletonStatus::kBadChecksum)], 100U);
  EXPECT_GT(k.stale, 100U);
  EXPECT_GT(k.out_of_order, 100U);
  EXPECT_GT(k.body_switch, 100U);
}

hostsim::OperatorScript script() {
  return hostsim::parse_operator_script(
      "rate_hz: 30\nseed: 3\nnoise_m: 0.004\ndropout: {probability: 0.05, max_frames: 3}\nlatency_s: 0.04\n"
      "steps:\n"
      "  - {action: stand, duration_s: 1.0}\n"
      "  - {action: kick_left, duration_s: 0.8}\n"
      "  - {action: move_hands, duration_s: 2.0, translation_m: [0.1, 0.05, 0], rotation_deg: [0, 0, 20]}\n"
      "  - {action: hands_together, duration_s: 1.0}\n"
      "  - {action: lost, duration_s: 1.0}\n"
      "  - {action: low_confidence, duration_s: 0.5}\n"
      "  - {action: hands_apart, duration_s: 1.0}\n"
      "  - {action: walk, duration_s: 1.0, translation_m: [0.3, 0, 0]}\n",
      "rt.yaml");
}

template <typename Source>
Tally lockstep(Source& src, std::int64_t t0, std::int64_t t1) noexcept {
  Tally t;
  for (std::int64_t now = t0; now < t1; now += 2'000'000) {  // a 500 Hz cycle
    src.advance_to(now);
    SkeletonFrame f;
    switch (src.read(f)) {
      case LinkStatus::kOk: ++t.ok; break;
      case LinkStatus::kLost: ++t.lost; break;
      default: ++t.no_data; break;
    }
  }
  return t;
}

TEST(ZeroAllocSkeleton, SimulatedAndReplayedOperator) {
  const hostsim::OperatorScript s = script();
  hostsim::SimulatedOperator op(s);
  hostsim::ReplayedOperator replay(op.record());
  const auto t_end = static_cast<std::int64_t>((op.duration_s() + 1.0) * 1e9);
  (void)lockstep(op, 0, 50'000'000);  // warm-up
  (void)lockstep(replay, 0, 50'000'000);
  reset_first_event();
  Tally a, b;
  AllocationCounts c;
  {
    ScopedAllocationTracking tracking;
    a = lockstep(op, 50'000'000, t_end);
    b = lockstep(replay, 50'000'000, t_end);
    c = tracking.stop();
  }
  EXPECT_TRUE(c.clean()) << "SimulatedOperator / ReplayedOperator advance_to + read: " << describe(c);
  if (!c.clean()) print_first_event(stderr);
  EXPECT_GT(a.ok, 150U);  // ~30 Hz over the ~7 s of the script with frames (and 1 s past it)
  EXPECT_GT(a.lost, 0U);  // the lost step
  EXPECT_GT(a.no_data, 1000U);
  EXPECT_GT(b.ok, 150U);  // the replay ends with the recording
  EXPECT_GT(b.lost, 0U);
}

}  // namespace
}  // namespace dualarm::rt_test
