#pragma once
/// @file The testable cores of `dualarm probe ft --rdt` and `dualarm probe robot --hsc`: talk to a
/// real sensor or robot bridge through the real drivers and report what the link does. Tools, not
/// the cycle: they block and allocate. `probe robot` sends keep-alives only, never motion.

#include <dualarm/control/types.hpp>
#include <dualarm/drivers/hsc_link.hpp>
#include <dualarm/drivers/rdt_port.hpp>

#include <cstdint>
#include <string>

namespace dualarm::tools {

struct ProbeFtRdtOptions {
  drivers::UdpEndpoint sensor{0x7F000001U, drivers::kRdtPort};
  drivers::UdpEndpoint local{0, 0};  ///< bind address (0.0.0.0: any; port 0: ephemeral)
  drivers::RdtScale scale{};
  std::uint32_t samples = 1000;  ///< records to collect, >= 1 (read every 2 ms, as the cycle does)
  bool bias = false;             ///< software bias (0x0042) before streaming
  double timeout_s = 2.0;        ///< for the first record, and for silence while collecting
};

struct ProbeFtRdtResult {
  std::string sensor;         ///< "a.b.c.d:port"
  std::uint64_t samples = 0;  ///< valid records received (in order) while measuring
  double elapsed_s = 0.0;     ///< from the start of measuring to the last record [s]
  double rate_hz = 0.0;       ///< samples / elapsed_s
  double max_gap_ms = 0.0;    ///< longest time without a new record, at 2 ms resolution [ms]
  drivers::FtPortCounters counters{};
  double loss_ratio = 0.0;  ///< lost / (lost + samples)
  drivers::RdtStatusBits last_status{};
  std::uint32_t last_rdt_sequence = 0, last_ft_sequence = 0;
  control::Vector6d mean_wrench_S = control::Vector6d::Zero();  ///< [N m; N]
  control::Vector6d last_wrench_S = control::Vector6d::Zero();  ///< [N m; N]
  bool timed_out = false;  ///< the stream went silent for timeout_s before `samples`
};

/// @throws std::runtime_error when the sensor sends nothing valid within timeout_s (naming it).
[[nodiscard]] ProbeFtRdtResult probe_ft_rdt(const ProbeFtRdtOptions& options);
[[nodiscard]] std::string probe_ft_rdt_json(const ProbeFtRdtResult& r);
[[nodiscard]] std::string probe_ft_rdt_text(const ProbeFtRdtResult& r);

struct ProbeRobotOptions {
  drivers::UdpEndpoint robot{0x7F000001U, 0};
  drivers::UdpEndpoint local{0, 0};
  double duration_s = 2.0;  ///< keep-alives for this long [s]
  double period_s = 0.002;  ///< one keep-alive per period [s]
  double connect_timeout_s = 2.0;
};

struct ProbeRobotResult {
  std::string robot;
  std::uint64_t keepalives_sent = 0;
  std::uint64_t states = 0;  ///< valid states accepted
  double state_rate_hz = 0.0;
  drivers::HscLinkCounters counters{};
  drivers::HscRoundTrip round_trip{};
  std::string link_state;    ///< of the session at the end ("ok", "lost", ...)
  std::uint32_t status = 0;  ///< last status word
  std::uint32_t alarm_code = 0;
  std::array<double, control::kNumJoints> q_rad{};  ///< last measured joint angles
  double max_applied_increment_rad = 0.0;           ///< largest |applied dq| the robot reported (must be 0)
};

/// @throws std::runtime_error when the robot does not answer within connect_timeout_s.
[[nodiscard]] ProbeRobotResult probe_robot(const ProbeRobotOptions& options);
[[nodiscard]] std::string probe_robot_json(const ProbeRobotResult& r);
[[nodiscard]] std::string probe_robot_text(const ProbeRobotResult& r);

/// Names of the HSC status bits set in `status` ("servo_on", "hsc_active", ...).
[[nodiscard]] std::string hsc_status_names(std::uint32_t status);

}  // namespace dualarm::tools
