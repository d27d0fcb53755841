#include <dualarm/hostsim/ati_can_server.hpp>

#include <dualarm/drivers/detail/bytes.hpp>

#include <Eigen/LU>

#include <algorithm>
#include <bit>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace dualarm::hostsim {

using drivers::AtiCanOpcode;
using drivers::CanFrame;
using drivers::CanIoStatus;
using drivers::CanRxFrame;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Uniform in [-1, 1) from the top 53 bits (identical on every platform for a given seed).
double uniform_pm1(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-52 - 1.0; }

}  // namespace

AtiCanServerParams make_ati_can_server_params(std::uint64_t seed) {
  AtiCanServerParams p;
  // Gauge response of a three-beam sensor, beams at phi_k: on each beam a shear gauge (tangential
  // force and Tz) and a bending gauge (Fz and the tilting moments). G maps a normalised wrench
  // [Fx Fy Fz Tx Ty Tz] to the gauges; the calibration is its inverse.
  Matrix6d G = Matrix6d::Zero();
  for (int k = 0; k < 3; ++k) {
    const double phi = 2.0 * kPi * k / 3.0 + kPi / 6.0;
    G.row(2 * k) << -std::sin(phi), std::cos(phi), 0.0, 0.0, 0.0, 1.0;
    G.row(2 * k + 1) << 0.0, 0.0, 1.0, std::sin(phi), -std::cos(phi), 0.0;
  }
  const Matrix6d S = G.inverse();
  std::mt19937_64 rng(seed);
  Matrix6d P;
  for (int r = 0; r < 6; ++r) {
    const double row_scale = S.row(r).cwiseAbs().maxCoeff();
    for (int c = 0; c < 6; ++c) P(r, c) = 0.08 * row_scale * uniform_pm1(rng);
  }
  // Row scales: a full-scale single-axis load gives gauges of about 20000 counts (60 % of range).
  const double full_scale_counts[6] = {290.0 * p.counts_per_force, 290.0 * p.counts_per_force,
                                       580.0 * p.counts_per_force, 10.0 * p.counts_per_torque,
                                       10.0 * p.counts_per_torque, 10.0 * p.counts_per_torque};
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      p.M(r, c) = static_cast<double>(static_cast<float>(full_scale_counts[r] / 20000.0 * (S(r, c) + P(r, c))));
  for (auto& o : p.gauge_offsets) o = static_cast<std::int16_t>(std::lround(1500.0 * uniform_pm1(rng)));
  return p;
}

AtiCanSensorServer::AtiCanSensorServer(drivers::CanBus& bus, const AtiCanServerParams& params)
    : bus_(bus), params_(params) {
  if (params_.base > drivers::kAtiCanMaxBase)
    throw std::invalid_argument("AtiCanServerParams.base: " + std::to_string(params_.base) + " > 0x7F");
  if (params_.counts_per_force == 0 || params_.counts_per_torque == 0)
    throw std::invalid_argument("AtiCanServerParams.counts_per_force/torque: must be > 0");
  if (params_.max_requests_per_service == 0)
    throw std::invalid_argument("AtiCanServerParams.max_requests_per_service: must be > 0");
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) params_.M(r, c) = static_cast<double>(static_cast<float>(params_.M(r, c)));
  if (!params_.M.allFinite()) throw std::invalid_argument("AtiCanServerParams.M: not finite");
  const Eigen::FullPivLU<Matrix6d> lu(params_.M);
  if (!lu.isInvertible()) throw std::invalid_argument("AtiCanServerParams.M: not invertible");
  M_inv_ = lu.inverse();
}

drivers::AtiCanCalibration AtiCanSensorServer::calibration() const {
  drivers::AtiCanCalibration c;
  c.M = params_.M;
  c.counts_per_force = static_cast<double>(params_.counts_per_force);
  c.counts_per_torque = static_cast<double>(params_.counts_per_torque);
  return c;
}

std::array<std::int16_t, 6> AtiCanSensorServer::gauges_for(const control::Vector6d& wrench_S) const noexcept {
  control::Vector6d counts;  // [F; T] in F/T counts
  counts.head<3>() = wrench_S.tail<3>() * static_cast<double>(params_.counts_per_force);
  counts.tail<3>() = wrench_S.head<3>() * static_cast<double>(params_.counts_per_torque);
  const control::Vector6d g = M_inv_ * counts;
  std::array<std::int16_t, 6> out{};
  for (int i = 0; i < 6; ++i) {
    double v = std::round(g[i]) + static_cast<double>(params_.gauge_offsets[static_cast<std::size_t>(i)]);
    if (std::isnan(v)) v = 32767.0;
    v = std::clamp(v, -32768.0, 32767.0);
    out[static_cast<std::size_t>(i)] = static_cast<std::int16_t>(v);
  }
  if (faults_.saturate_gauge >= 0 && faults_.saturate_gauge < 6)
    out[static_cast<std::size_t>(faults_.saturate_gauge)] = 32767;
  return out;
}

void AtiCanSensorServer::send(const CanFrame& f) noexcept {
  if (bus_.send(f) != CanIoStatus::kOk) ++counters_.send_failures;
}

void AtiCanSensorServer::answer(std::uint8_t opcode, const CanFrame& request,
                                const control::Vector6d& wrench_S) noexcept {
  using drivers::ati_can_id;
  using drivers::detail::store_be16;
  using drivers::detail::store_be32;
  const std::uint8_t base = params_.base;
  auto op = [](std::uint8_t o) { return static_cast<AtiCanOpcode>(o); };
  switch (op(opcode)) {
    case AtiCanOpcode::kReadSg: {
      ++counters_.sg_answers;
      const std::array<std::int16_t, 6> g = gauges_for(wrench_S);
      auto u = [](std::int16_t v) { return static_cast<std::uint16_t>(v); };
      CanFrame a{ati_can_id(base, AtiCanOpcode::kReadSg), 8, {}};
      store_be16(a.data.data(), static_cast<std::uint16_t>(params_.status | faults_.extra_status_bits));
      store_be16(a.data.data() + 2, u(g[0]));
      store_be16(a.data.data() + 4, u(g[2]));
      store_be16(a.data.data() + 6, u(g[4]));
      if (faults_.wrong_dlc) a.dlc = 7;
      CanFrame b{ati_can_id(base, AtiCanOpcode::kReadSgSecond), 6, {}};
      store_be16(b.data.data(), u(g[1]));
      store_be16(b.data.data() + 2, u(g[3]));
      store_be16(b.data.data() + 4, u(g[5]));
      if (!faults_.drop_first_frame) send(a);
      if (!faults_.drop_second_frame) send(b);
      return;
    }
    case AtiCanOpcode::kReadMatrix: {
      const auto row = static_cast<Eigen::Index>(request.data[0]);
      const AtiCanOpcode parts[3] = {AtiCanOpcode::kReadMatrix, AtiCanOpcode::kMatrixColumns23,
                                     AtiCanOpcode::kMatrixColumns45};
      for (int part = 0; part < 3; ++part) {
        CanFrame f{ati_can_id(base, parts[part]), 8, {}};
        store_be32(f.data.data(), std::bit_cast<std::uint32_t>(static_cast<float>(params_.M(row, 2 * part))));
        store_be32(f.data.data() + 4, std::bit_cast<std::uint32_t>(static_cast<float>(params_.M(row, 2 * part + 1))));
        send(f);
      }
      return;
    }
    case AtiCanOpcode::kReadSerial: {
      CanFrame f{ati_can_id(base, AtiCanOpcode::kReadSerial), 8, {}};
      for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(params_.serial[i]);
      send(f);
      return;
    }
    case AtiCanOpcode::kReadCountsPerUnit: {
      CanFrame f{ati_can_id(base, AtiCanOpcode::kReadCountsPerUnit), 8, {}};
      store_be32(f.data.data(), params_.counts_per_force);
      store_be32(f.data.data() + 4, params_.counts_per_torque);
      send(f);
      return;
    }
    case AtiCanOpcode::kReadFirmware: {
      CanFrame f{ati_can_id(base, AtiCanOpcode::kReadFirmware), 4, {}};
      f.data[0] = params_.firmware.major;
      f.data[1] = params_.firmware.minor;
      store_be16(f.data.data() + 2, params_.firmware.build);
      send(f);
      return;
    }
    default: return;
  }
}

std::uint32_t AtiCanSensorServer::service(const control::Vector6d& wrench_S) noexcept {
  std::uint32_t seen = 0;
  CanRxFrame rx;
  for (std::uint32_t i = 0; i < params_.max_requests_per_service; ++i) {
    const CanIoStatus s = bus_.receive(rx);
    if (s == CanIoStatus::kNoData || s == CanIoStatus::kError) break;
    if (s == CanIoStatus::kErrorFrame) {
      ++counters_.error_frames;
      continue;
    }
    if (s != CanIoStatus::kOk) continue;
    const CanFrame& f = rx.frame;
    const bool ours = (f.id >> 4) == params_.base;
    const auto opcode = static_cast<std::uint8_t>(f.id & 0xFU);
    // The request forms: no data, except the matrix row (dlc 1, row 0..5).
    bool request = false;
    switch (static_cast<AtiCanOpcode>(opcode)) {
      case AtiCanOpcode::kReadSg:
      case AtiCanOpcode::kReadSerial:
      case AtiCanOpcode::kReadCountsPerUnit:
      case AtiCanOpcode::kReadFirmware: request = f.dlc == 0; break;
      case AtiCanOpcode::kReadMatrix: request = f.dlc == 1 && f.data[0] <= 5; break;
      default: break;
    }
    if (!ours || !request) {
      ++counters_.ignored;
      continue;
    }
    ++counters_.requests;
    ++seen;
    if (faults_.silent || (faults_.unanswered_opcodes & (1U << opcode)) != 0) {
      ++counters_.unanswered;
      continue;
    }
    answer(opcode, f, wrench_S);
  }
  return seen;
}

}  // namespace dualarm::hostsim
