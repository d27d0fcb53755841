#pragma once
/// @file A simulated ATI NETCANOEM node (drivers/ati_can.hpp) on the far end of a CanBus: it
/// answers the requests the driver makes, with the drivers' own codecs, from the wrench that whoever
/// owns the simulated world passes in (e.g. FtSensorModel::latest().wrench_S, so noise and the
/// sensor model's saturation come from the same plant and contact model).
///
/// The gauges of an SG answer invert the calibration the driver will apply:
///   c  = [F · CPF; T · CPT]                          (wrench_S = [T; F], [N m; N])
///   sg = saturate(round(M⁻¹ · c) + gauge_offsets)   to [−32768, 32767], per gauge
/// sent in wire order (status, sg0, sg2, sg4 | sg1, sg3, sg5). So the driver's
/// M · (sg − offsets) ./ [CPF, CPT] reproduces the wrench to within the quantisation error
/// |ΔF_r| ≤ ½ Σ_j |M_rj| / CPF (rows Fx..Fz), |ΔT_r| ≤ ½ Σ_j |M_rj| / CPT (rows Tx..Tz), unless a
/// gauge saturates. M is float-representable (it crosses the wire as IEEE-754 single).
///
/// Passive: service() is called by the owner of the simulated world (no threads inside). One thread.

#include <dualarm/control/types.hpp>
#include <dualarm/drivers/ati_can.hpp>
#include <dualarm/drivers/can_bus.hpp>

#include <array>
#include <cstdint>

namespace dualarm::hostsim {

struct AtiCanServerParams {
  std::uint8_t base = drivers::kAtiCanDefaultBase;
  /// Rows Fx..Tz, columns sg0..sg5 [F/T counts per gauge count]; rounded to float on construction.
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  std::uint32_t counts_per_force = 16;          ///< [counts/N] (Mini45 SI-290-10: 1/16 N)
  std::uint32_t counts_per_torque = 752;        ///< [counts/(N m)] (Mini45 SI-290-10: 1/752 N m)
  std::array<std::int16_t, 6> gauge_offsets{};  ///< unloaded gauge readings, sg0..sg5
  std::array<char, 8> serial{'F', 'T', '2', '4', '0', '4', '2', '\0'};
  drivers::AtiFirmwareVersion firmware{2, 5, 300};
  std::uint16_t status = 0;                     ///< status word of every SG answer
  std::uint32_t max_requests_per_service = 64;  ///< bound of one service() call
};

/// A realistic calibration: a Mini45-like SI-290-10 sensor (±290 N in x/y, ±580 N in z, ±10 N m)
/// whose full-scale wrench uses about 60 % of the gauge range; M = D · (S + P) with S the
/// sign/coupling pattern of a six-gauge hexagonal beam sensor, P a seeded perturbation (up to 8 %
/// of the row's scale) so the matrix is non-diagonal, non-symmetric and well conditioned
/// (cond(M) below 5: with CPF 16 and CPT 752 the row scales D are within a factor 2).
/// Gauge offsets are seeded in ±1500 counts.
[[nodiscard]] AtiCanServerParams make_ati_can_server_params(std::uint64_t seed = 1);

/// Faults for tests.
struct AtiCanServerFaults {
  bool silent = false;                   ///< answer nothing
  std::uint16_t unanswered_opcodes = 0;  ///< bit op: requests with that opcode get no answer
  bool drop_second_frame = false;        ///< SG answers: send only the first frame
  bool drop_first_frame = false;         ///< SG answers: send only the second frame (orphans)
  bool wrong_dlc = false;                ///< SG answers: the first frame with dlc 7
  int saturate_gauge = -1;               ///< 0..5: that gauge reads +32767 in every SG answer
  std::uint16_t extra_status_bits = 0;   ///< or-ed into the status word
};

/// What service() did (cumulative counters in counters()).
struct AtiCanServerCounters {
  std::uint64_t requests = 0;       ///< frames of this node's request ids served or refused
  std::uint64_t sg_answers = 0;     ///< SG read requests answered
  std::uint64_t ignored = 0;        ///< frames that are not a request of this node
  std::uint64_t unanswered = 0;     ///< requests left unanswered by a fault
  std::uint64_t send_failures = 0;  ///< answer frames the bus refused
  std::uint64_t error_frames = 0;   ///< error frames received
};

class AtiCanSensorServer {
 public:
  /// Keeps a reference to `bus` (the node's end). M is rounded to float here.
  /// @throws std::invalid_argument if the base is > 0x7F, counts are 0, or M is not invertible.
  AtiCanSensorServer(drivers::CanBus& bus, const AtiCanServerParams& params);

  /// Drains at most max_requests_per_service received frames and answers each request with the
  /// wrench `wrench_S` = [T; F] in S [N m; N]. @return the number of requests seen.
  /// @note Real-time safe: no allocation, no locks, no throw (fixed-size math, non-blocking I/O).
  std::uint32_t service(const control::Vector6d& wrench_S) noexcept;

  /// The gauges (sg0..sg5) an SG answer carries for `wrench_S`, faults included. @note RT safe.
  [[nodiscard]] std::array<std::int16_t, 6> gauges_for(const control::Vector6d& wrench_S) const noexcept;

  [[nodiscard]] AtiCanServerFaults& faults() noexcept { return faults_; }
  [[nodiscard]] const AtiCanServerParams& params() const noexcept { return params_; }
  /// The calibration the node reports (M as float values, counts as doubles).
  [[nodiscard]] drivers::AtiCanCalibration calibration() const;
  [[nodiscard]] const AtiCanServerCounters& counters() const noexcept { return counters_; }

 private:
  void answer(std::uint8_t opcode, const drivers::CanFrame& request, const control::Vector6d& wrench_S) noexcept;
  void send(const drivers::CanFrame& f) noexcept;

  drivers::CanBus& bus_;
  AtiCanServerParams params_;
  Eigen::Matrix<double, 6, 6> M_inv_;
  AtiCanServerFaults faults_;
  AtiCanServerCounters counters_;
};

}  // namespace dualarm::hostsim
