#pragma once
/// @file Injected faults for the simulators (`--fault KIND@T`). World faults change the simulated
/// object or sensors; wire faults (with `--wire`) change what travels between the simulator and
/// the drivers. Each starts at T seconds of simulated time and stays.

#include <string>

namespace dualarm::sim {

/// One injected fault.
///  World: `slip` friction drops to a tenth; `crush` the object stiffens 6x; `ft-stale` the left
///  sensor stops updating; `ft-bias` the left sensor's force z gains +15 N.
///  Wire (need --wire), on every datagram the simulator sends: `wire-loss` 5 % dropped;
///  `wire-delay` all 30 ms late; `wire-reorder` 10 % held back one period; `wire-duplicate` 10 %
///  sent twice;
///  `wire-corrupt` 5 % corrupted (a flipped bit on HSC, a truncated record on RDT, which has no
///  checksum); `wire-spoof` every datagram also sent from a wrong port; `rdt-stop` the left
///  sensor's RDT stream stops; `can-stop` the left CAN sensor stops answering (with
///  --ft-transport can); `hsc-stop` the robot stops answering. The UDP faults act on the UDP
///  links only (HSC, and RDT when the sensors are on RDT).
struct InjectedFault {
  std::string kind;
  double t_s = 0.0;
};

/// Parses "kind@T" (T in seconds). @throws std::invalid_argument naming the text and the kinds.
[[nodiscard]] InjectedFault parse_fault(const std::string& text);
/// @return true for the kinds that act on the wire (they need --wire).
[[nodiscard]] bool is_wire_fault(const std::string& kind) noexcept;

}  // namespace dualarm::sim
