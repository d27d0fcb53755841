#include <dualarm/firmware/telemetry.hpp>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace dualarm::firmware {
namespace {

void put(std::FILE* out, double v) { std::fprintf(out, ",%.17g", v); }

}  // namespace

std::string csv_header() {
  std::string h = "cycle,t_s";
  for (const char* prefix : {"q_meas", "q_cmd", "dq"})
    for (int i = 0; i < control::kNumJoints; ++i) h.append(",").append(prefix).append("_").append(std::to_string(i));
  for (const char* side : {"l", "r"})
    for (const char* c : {"rx", "ry", "rz", "px", "py", "pz"}) h.append(",e_").append(side).append("_").append(c);
  h += ",pos_err_l_m,pos_err_r_m,rot_err_l_rad,rot_err_r_rad,sigma_min,damping,velocity_scale";
  h += ",flags,control_status,link_status,wake_latency_us,period_us,compute_us,missed";
  h += ",grasp_phase,grasp_faults,F_L_x,F_L_y,F_L_z,F_R_x,F_R_y,F_R_z,squeeze_l_n,squeeze_r_n";
  h += ",squeeze_setpoint_l_n,squeeze_setpoint_r_n,weight_estimate_n";
  for (const char* prefix : {"obj_est", "obj_true"})
    for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"}) h.append(",").append(prefix).append("_").append(c);
  h += ",sup_state";
  for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"}) h.append(",obj_cmd_").append(c);
  return h;
}

void write_csv_row(std::FILE* out, const TelemetryRow& r) {
  std::fprintf(out, "%llu", static_cast<unsigned long long>(r.cycle));
  put(out, r.t_s);
  for (double v : r.q_meas) put(out, v);
  for (double v : r.q_cmd) put(out, v);
  for (double v : r.dq) put(out, v);
  for (double v : r.error) put(out, v);
  for (double v : r.pos_err_m) put(out, v);
  for (double v : r.rot_err_rad) put(out, v);
  put(out, r.sigma_min);
  put(out, r.damping);
  put(out, r.velocity_scale);
  std::fprintf(out, ",%u,%u,%u", r.flags, static_cast<unsigned>(r.control_status),
               static_cast<unsigned>(r.link_status));
  put(out, r.wake_latency_us);
  put(out, r.period_us);
  put(out, r.compute_us);
  std::fprintf(out, ",%u", r.missed);
  std::fprintf(out, ",%u,%u", static_cast<unsigned>(r.grasp_phase), r.grasp_faults);
  for (double v : r.F_L_B) put(out, v);
  for (double v : r.F_R_B) put(out, v);
  for (double v : r.squeeze_n) put(out, v);
  for (double v : r.squeeze_setpoint_n) put(out, v);
  put(out, r.weight_estimate_n);
  for (double v : r.X_BO_hat) put(out, v);
  for (double v : r.X_BO_true) put(out, v);
  std::fprintf(out, ",%u", static_cast<unsigned>(r.sup_state));
  for (double v : r.X_BO_cmd) put(out, v);
  std::fputc('\n', out);
}

TelemetryLogger::TelemetryLogger(TelemetryRing& ring, const std::string& path) : ring_(ring), path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) throw std::runtime_error(path + ": cannot open the log for writing: " + std::strerror(errno));
  std::fprintf(file_, "%s\n", csv_header().c_str());
  thread_ = std::thread([this] { run(); });
}

TelemetryLogger::~TelemetryLogger() { stop(); }

void TelemetryLogger::run() {
  TelemetryRow row;
  while (true) {
    bool any = false;
    while (ring_.try_pop(row)) {
      write_csv_row(file_, row);
      rows_written_.fetch_add(1, std::memory_order_release);
      any = true;
    }
    if (flush_requested_.exchange(false, std::memory_order_acq_rel)) std::fflush(file_);
    if (stop_.load(std::memory_order_acquire) && ring_.size() == 0) break;
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void TelemetryLogger::stop() {
  if (file_ == nullptr) return;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  std::fflush(file_);
  std::fclose(file_);
  file_ = nullptr;
}

}  // namespace dualarm::firmware
