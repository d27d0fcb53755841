#pragma once
/// @file The testable core of `dualarm probe ft --can IFACE [--base-id 0x20] [--json]`: talk to one
/// ATI NETCANOEM sensor over a CanBus (SocketCanBus on a real interface, the seqpacket pair in
/// tests) through the real driver (AtiCanFtPort): start-up (identity and calibration), optional
/// host-side bias, then one poll per period for the requested duration; report rate, loss, status
/// and the wrench. A tool, not the cycle: it blocks and allocates.

#include <dualarm/control/types.hpp>
#include <dualarm/drivers/ati_can.hpp>
#include <dualarm/drivers/can_bus.hpp>

#include <chrono>
#include <cstdint>
#include <string>

namespace dualarm::tools {

struct ProbeFtCanOptions {
  std::uint8_t base_id = drivers::kAtiCanDefaultBase;  ///< NETCANOEM base, 0..0x7F
  double duration_s = 2.0;                             ///< measuring time [s], > 0
  std::uint32_t period_us = 2000;                      ///< one poll per period [us], >= 100
  bool bias = false;                                   ///< take a host-side bias before measuring
  std::uint32_t bias_samples = 100;                    ///< samples averaged for the bias, >= 1
  std::uint32_t stale_cycles = 5;                      ///< the driver's stale rule
  std::chrono::milliseconds startup_timeout{100};      ///< per start-up request try
  std::uint32_t startup_retries = 3;
};

struct ProbeFtCanResult {
  std::string interface_name;  ///< CanBus::name()
  std::uint8_t base_id = 0;
  std::string serial;
  drivers::AtiFirmwareVersion firmware;
  double counts_per_force = 0;   ///< [counts/N]
  double counts_per_torque = 0;  ///< [counts/(N m)]
  bool biased = false;           ///< a bias was requested and completed
  std::array<double, 6> bias_gauges{};

  double elapsed_s = 0;        ///< measuring time actually spent [s]
  double rate_hz = 0;          ///< samples / elapsed_s [Hz]
  double poll_rate_hz = 0;     ///< polls / elapsed_s [Hz]
  std::uint64_t cycles = 0;    ///< read() calls while measuring
  std::uint64_t polls = 0;     ///< SG read requests sent while measuring
  std::uint64_t samples = 0;   ///< samples delivered while measuring
  std::uint64_t answered = 0;  ///< polls answered within their cycle (answered + lost = polls)
  std::uint64_t lost = 0;      ///< polls not answered within their cycle
  std::uint64_t late = 0;      ///< answers that came after their poll was counted lost
  double loss_ratio = 0;       ///< lost / polls
  std::uint64_t stale_cycles = 0;
  std::uint64_t malformed = 0;
  std::uint64_t orphans = 0;        ///< second halves without a first half
  std::uint64_t incomplete = 0;     ///< first halves without a second half
  std::uint64_t status_errors = 0;  ///< samples with status bit 15 (not used)
  std::uint64_t saturated_samples = 0;
  std::uint64_t error_frames = 0;
  std::uint64_t bus_off_events = 0;
  std::uint64_t transport_errors = 0;
  drivers::AtiCanStatusBits last_status;
  control::Vector6d mean_wrench_S = control::Vector6d::Zero();  ///< [N m; N] over the samples
  control::Vector6d last_wrench_S = control::Vector6d::Zero();  ///< [N m; N]
};

/// Runs the probe on `bus` (whose receive filter should pass the sensor's answer ids,
/// drivers::ati_can_answer_ids(base_id); the bus is not reconfigured here).
/// @throws std::invalid_argument for bad options; std::runtime_error when the sensor does not
/// start (the driver's message: what was not answered) or the bias does not complete in
/// 2 × bias_samples periods + 1 s.
[[nodiscard]] ProbeFtCanResult probe_ft_can(drivers::CanBus& bus, const ProbeFtCanOptions& options);

/// The result as one JSON object (keys in snake_case; wrench as {"torque_nm": [x, y, z],
/// "force_n": [x, y, z]}).
[[nodiscard]] std::string probe_ft_can_json(const ProbeFtCanResult& r);

/// The result for people: a few aligned lines.
[[nodiscard]] std::string probe_ft_can_text(const ProbeFtCanResult& r);

}  // namespace dualarm::tools
