#include <dualarm/sim/faults.hpp>

#include <array>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

namespace dualarm::sim {

namespace {
constexpr std::array<std::string_view, 7> kWorldKinds{"slip",         "crush",       "ft-stale", "ft-bias",
                                                      "robot-silent", "object-gone", "ft-nan"};
constexpr std::array<std::string_view, 9> kWireKinds{"wire-loss",      "wire-delay",   "wire-reorder",
                                                     "wire-duplicate", "wire-corrupt", "wire-spoof",
                                                     "rdt-stop",       "can-stop",     "hsc-stop"};
}  // namespace

bool is_wire_fault(const std::string& kind) noexcept {
  for (std::string_view k : kWireKinds)
    if (k == kind) return true;
  return false;
}

InjectedFault parse_fault(const std::string& text) {
  const auto at = text.find('@');
  if (at == std::string::npos) throw std::invalid_argument("--fault '" + text + "': expected KIND@T (e.g. slip@8)");
  InjectedFault f;
  f.kind = text.substr(0, at);
  bool known = is_wire_fault(f.kind);
  for (std::string_view k : kWorldKinds) known = known || k == f.kind;
  if (!known)
    throw std::invalid_argument(
        "--fault '" + text +
        "': kind must be slip, crush, ft-stale, ft-bias, object-gone, robot-silent or ft-nan (lockstep), or (with "
        "--wire) wire-loss, "
        "wire-delay, wire-reorder, wire-duplicate, wire-corrupt, wire-spoof, rdt-stop, can-stop, hsc-stop");
  char* end = nullptr;
  const std::string t = text.substr(at + 1);
  f.t_s = std::strtod(t.c_str(), &end);
  if (t.empty() || *end != '\0' || !std::isfinite(f.t_s) || f.t_s < 0.0)
    throw std::invalid_argument("--fault '" + text + "': T must be a time >= 0 in seconds");
  return f;
}

}  // namespace dualarm::sim
