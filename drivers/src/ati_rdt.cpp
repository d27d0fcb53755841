#include <dualarm/drivers/ati_rdt.hpp>
#include <dualarm/drivers/detail/bytes.hpp>

#include <cmath>
#include <cstdlib>
#include <limits>

namespace dualarm::drivers {

using namespace detail;

RdtStatus encode_rdt_request(RdtCommand command, std::uint32_t sample_count,
                             std::array<std::uint8_t, kRdtRequestSize>& out) noexcept {
  switch (command) {
    case RdtCommand::kStopStreaming:
    case RdtCommand::kStartRealTimeStreaming:
    case RdtCommand::kSetSoftwareBias: break;
    default: return RdtStatus::kBadCommand;
  }
  store_be16(out.data(), kRdtRequestHeader);
  store_be16(out.data() + 2, static_cast<std::uint16_t>(command));
  store_be32(out.data() + 4, sample_count);
  return RdtStatus::kOk;
}

RdtStatus decode_rdt_record(std::span<const std::uint8_t> in, RdtRecord& out) noexcept {
  if (in.size() != kRdtRecordSize) return RdtStatus::kBadLength;
  const std::uint8_t* p = in.data();
  out.rdt_sequence = load_be32(p);
  out.ft_sequence = load_be32(p + 4);
  out.status = load_be32(p + 8);
  for (std::size_t i = 0; i < 6; ++i) out.counts[i] = load_be_i32(p + 12 + 4 * i);
  return RdtStatus::kOk;
}

namespace {
// Finite, positive, and large enough that the largest count, 2^31 in magnitude, divided by it is
// still finite (a tiny positive scale such as 1e-300 would turn counts into Inf: found by
// tests/fuzz/fuzz_rdt.cpp). Division rounds monotonically, so this bounds every count.
bool usable_counts_per_unit(double c) noexcept {
  return std::isfinite(c) && c > 0.0 && std::isfinite(2147483648.0 / c);
}
}  // namespace

RdtStatus rdt_to_measurement(const RdtRecord& record, const RdtScale& scale, control::FtMeasurement& out) noexcept {
  if (!usable_counts_per_unit(scale.counts_per_force) || !usable_counts_per_unit(scale.counts_per_torque))
    return RdtStatus::kBadScale;
  for (int i = 0; i < 3; ++i) {
    out.wrench_S[i] = static_cast<double>(record.counts[3 + i]) / scale.counts_per_torque;
    out.wrench_S[3 + i] = static_cast<double>(record.counts[i]) / scale.counts_per_force;
  }
  out.sequence = record.rdt_sequence;
  out.saturated = decode_rdt_status(record.status).saturation;
  return RdtStatus::kOk;
}

void encode_rdt_record(const RdtRecord& record, std::array<std::uint8_t, kRdtRecordSize>& out) noexcept {
  std::uint8_t* p = out.data();
  store_be32(p, record.rdt_sequence);
  store_be32(p + 4, record.ft_sequence);
  store_be32(p + 8, record.status);
  for (std::size_t i = 0; i < 6; ++i) store_be32(p + 12 + 4 * i, static_cast<std::uint32_t>(record.counts[i]));
}

RdtStatus decode_rdt_request(std::span<const std::uint8_t> in, RdtCommand& command,
                             std::uint32_t& sample_count) noexcept {
  if (in.size() != kRdtRequestSize) return RdtStatus::kBadLength;
  if (load_be16(in.data()) != kRdtRequestHeader) return RdtStatus::kBadCommand;
  const std::uint16_t c = load_be16(in.data() + 2);
  switch (static_cast<RdtCommand>(c)) {
    case RdtCommand::kStopStreaming:
    case RdtCommand::kStartRealTimeStreaming:
    case RdtCommand::kSetSoftwareBias: break;
    default: return RdtStatus::kBadCommand;
  }
  command = static_cast<RdtCommand>(c);
  sample_count = load_be32(in.data() + 4);
  return RdtStatus::kOk;
}

namespace {
std::int32_t to_counts(double value, double per_unit, bool& saturated) noexcept {
  const double c = std::round(value * per_unit);
  constexpr double kMax = 2147483647.0;
  if (!(c < kMax)) {  // also NaN
    saturated = true;
    return std::numeric_limits<std::int32_t>::max();
  }
  if (c < -kMax) {
    saturated = true;
    return std::numeric_limits<std::int32_t>::min();
  }
  return static_cast<std::int32_t>(c);
}
}  // namespace

RdtStatus measurement_to_rdt(const control::FtMeasurement& m, const RdtScale& scale, RdtRecord& out) noexcept {
  if (!(std::isfinite(scale.counts_per_force) && scale.counts_per_force > 0.0 &&
        std::isfinite(scale.counts_per_torque) && scale.counts_per_torque > 0.0))
    return RdtStatus::kBadScale;
  bool sat = m.saturated;
  for (std::size_t i = 0; i < 3; ++i) {
    out.counts[i] = to_counts(m.wrench_S[static_cast<Eigen::Index>(3 + i)], scale.counts_per_force, sat);
    out.counts[3 + i] = to_counts(m.wrench_S[static_cast<Eigen::Index>(i)], scale.counts_per_torque, sat);
  }
  out.status = sat ? (out.status | kRdtStatusSaturation) : (out.status & ~kRdtStatusSaturation);
  return RdtStatus::kOk;
}

RdtSeqResult RdtSequenceTracker::on_record(std::uint32_t rdt_sequence) noexcept {
  if (!have_) {
    got_this_cycle_ = true;
    have_ = true;
    last_ = rdt_sequence;
    ++received_;
    return RdtSeqResult::kFirst;
  }
  const std::int32_t d = sequence_distance(last_, rdt_sequence);
  // |d| as unsigned without overflowing at INT32_MIN.
  const std::uint32_t mag = d < 0 ? 0U - static_cast<std::uint32_t>(d) : static_cast<std::uint32_t>(d);
  if (mag > config_.restart_threshold) {
    last_ = rdt_sequence;
    got_this_cycle_ = true;
    ++received_;
    ++restarts_;
    return RdtSeqResult::kRestart;
  }
  if (d <= 0) {
    ++out_of_order_;  // a late or duplicate record is no sign of a live stream
    return RdtSeqResult::kOutOfOrder;
  }
  last_ = rdt_sequence;
  got_this_cycle_ = true;
  ++received_;
  if (d == 1) return RdtSeqResult::kInOrder;
  lost_ += mag - 1U;
  return RdtSeqResult::kGap;
}

bool RdtSequenceTracker::end_cycle() noexcept {
  if (got_this_cycle_) {
    got_this_cycle_ = false;
    missed_ = 0;
    stale_ = false;
  } else if (have_ && ++missed_ >= config_.stale_cycles) {
    stale_ = true;
  }
  return stale_;
}

}  // namespace dualarm::drivers
