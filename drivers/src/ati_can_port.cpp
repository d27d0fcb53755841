#include <dualarm/drivers/ati_can_port.hpp>

#include <Eigen/SVD>

#include <cstdio>
#include <stdexcept>
#include <string>

namespace dualarm::drivers {

namespace {

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%X", v);
  return buf;
}

AtiCanPortOptions checked(const AtiCanPortOptions& o) {
  auto bad = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument("AtiCanPortOptions." + field + ": " + why);
  };
  if (o.base > kAtiCanMaxBase) bad("base", hex(o.base) + " > 0x7F");
  if (o.stale_cycles < 1) bad("stale_cycles", "must be >= 1");
  if (o.max_frames_per_cycle < 2) bad("max_frames_per_cycle", "must be >= 2 (one poll is answered by two frames)");
  if (o.startup_timeout.count() <= 0) bad("startup_timeout", "must be > 0");
  if (o.startup_retries < 1) bad("startup_retries", "must be >= 1");
  if (!(o.max_condition_number > 1.0)) bad("max_condition_number", "must be > 1");
  return o;
}

}  // namespace

std::string AtiCanIdentity::serial_string() const {
  std::string s;
  for (const char c : serial) {
    if (c == '\0') break;
    s.push_back(c);
  }
  return s;
}

AtiCanFtPort::AtiCanFtPort(CanBus& bus, const AtiCanPortOptions& options)
    : bus_(bus), options_(checked(options)), assembler_(options.base) {
  (void)encode_ati_request(options_.base, AtiCanOpcode::kReadSg, poll_);  // base checked above
}

void AtiCanFtPort::startup_fail(const std::string& what) const {
  throw std::runtime_error("ATI CAN sensor base " + hex(options_.base) + " on " + std::string(bus_.name()) + ": " +
                           what);
}

void AtiCanFtPort::startup_drain() {
  CanRxFrame rx;
  for (int i = 0; i < 4096; ++i) {
    const CanIoStatus s = bus_.receive(rx);
    if (s == CanIoStatus::kNoData) return;
    if (s == CanIoStatus::kError) startup_fail("receive failed: errno " + std::to_string(bus_.last_errno()));
  }
}

void AtiCanFtPort::note_startup_error_frame(const CanRxFrame& rx, const std::string& what) {
  ++can_counters_.error_frames;
  last_error_ = rx.error;
  if (rx.error.bus_off) {
    ++can_counters_.bus_off_events;
    startup_fail("bus-off while waiting for the answer to '" + what + "'");
  }
}

// Sends `request` and waits for the frame with opcode `answer`; other frames are skipped. A late
// answer to an earlier try is as good as the answer to this one (same content).
CanFrame AtiCanFtPort::startup_query(const CanFrame& request, AtiCanOpcode answer, const std::string& what) {
  const std::uint32_t answer_id = ati_can_id(options_.base, answer);
  for (std::uint32_t attempt = 0; attempt < options_.startup_retries; ++attempt) {
    const CanIoStatus sent = bus_.send(request);
    if (sent == CanIoStatus::kError || sent == CanIoStatus::kRejected)
      startup_fail("sending '" + what + "' failed: " + to_string(sent) + ", errno " +
                   std::to_string(bus_.last_errno()));
    const auto deadline = std::chrono::steady_clock::now() + options_.startup_timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!bus_.wait_readable(deadline - std::chrono::steady_clock::now())) continue;
      CanRxFrame rx;
      for (;;) {
        const CanIoStatus s = bus_.receive(rx);
        if (s == CanIoStatus::kNoData) break;
        if (s == CanIoStatus::kError) startup_fail("receive failed: errno " + std::to_string(bus_.last_errno()));
        if (s == CanIoStatus::kErrorFrame) {
          note_startup_error_frame(rx, what);
          continue;
        }
        if (s == CanIoStatus::kOk && rx.frame.id == answer_id) return rx.frame;
      }
    }
  }
  startup_fail("no answer to '" + what + "' (id " + hex(request.id) + ", answer id " + hex(answer_id) + ") after " +
               std::to_string(options_.startup_retries) + " tries of " +
               std::to_string(options_.startup_timeout.count()) + " ms");
}

// One matrix row: one request answered by a burst of three frames (0x2, 0x3, 0x4). A try re-sends
// the request and keeps whichever parts arrive; before a retry, what is left of the earlier burst
// is drained, and after the last row everything is, so no duplicate is taken for another row.
void AtiCanFtPort::startup_matrix_row(std::uint8_t row, AtiCanCalibrationReader& reader) {
  static constexpr const char* kRowNames[6] = {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"};
  const std::string what = std::string("read matrix row ") + std::to_string(row) + " (" + kRowNames[row] + ")";
  CanFrame req;
  (void)encode_ati_matrix_request(options_.base, row, req);
  const std::uint32_t first_id = ati_can_id(options_.base, AtiCanOpcode::kReadMatrix);
  unsigned have = 0;  // bit p: part p (columns 2p, 2p+1) stored
  for (std::uint32_t attempt = 0; attempt < options_.startup_retries && have != 7U; ++attempt) {
    if (attempt > 0) startup_drain();
    const CanIoStatus sent = bus_.send(req);
    if (sent == CanIoStatus::kError || sent == CanIoStatus::kRejected)
      startup_fail("sending '" + what + "' failed: " + to_string(sent) + ", errno " +
                   std::to_string(bus_.last_errno()));
    const auto deadline = std::chrono::steady_clock::now() + options_.startup_timeout;
    while (have != 7U && std::chrono::steady_clock::now() < deadline) {
      if (!bus_.wait_readable(deadline - std::chrono::steady_clock::now())) continue;
      CanRxFrame rx;
      while (have != 7U) {
        const CanIoStatus s = bus_.receive(rx);
        if (s == CanIoStatus::kNoData) break;
        if (s == CanIoStatus::kError) startup_fail("receive failed: errno " + std::to_string(bus_.last_errno()));
        if (s == CanIoStatus::kErrorFrame) {
          note_startup_error_frame(rx, what);
          continue;
        }
        if (s != CanIoStatus::kOk || rx.frame.id < first_id || rx.frame.id > first_id + 2) continue;
        const unsigned part = rx.frame.id - first_id;
        if (const AtiCanStatus st = reader.on_matrix_frame(row, rx.frame); st != AtiCanStatus::kOk)
          startup_fail("bad answer to '" + what + "', columns " + std::to_string(2 * part) + "/" +
                       std::to_string(2 * part + 1) + ": " + to_string(st));
        have |= 1U << part;
      }
    }
  }
  if (have != 7U) {
    std::string missing;
    for (unsigned p = 0; p < 3; ++p) {
      if ((have & (1U << p)) != 0) continue;
      if (!missing.empty()) missing.append(", ");
      missing.append(hex(first_id + p));
    }
    startup_fail("no complete answer to '" + what + "' (id " + hex(req.id) + "; missing answer ids " + missing +
                 ") after " + std::to_string(options_.startup_retries) + " tries of " +
                 std::to_string(options_.startup_timeout.count()) + " ms");
  }
}

void AtiCanFtPort::start() {
  started_ = false;
  startup_drain();
  CanFrame req;

  (void)encode_ati_request(options_.base, AtiCanOpcode::kReadSerial, req);
  CanFrame f = startup_query(req, AtiCanOpcode::kReadSerial, "read serial number");
  if (const AtiCanStatus s = decode_ati_serial(f, options_.base, identity_.serial); s != AtiCanStatus::kOk)
    startup_fail(std::string("bad answer to 'read serial number': ") + to_string(s));

  (void)encode_ati_request(options_.base, AtiCanOpcode::kReadFirmware, req);
  f = startup_query(req, AtiCanOpcode::kReadFirmware, "read firmware version");
  if (const AtiCanStatus s = decode_ati_firmware(f, options_.base, identity_.firmware); s != AtiCanStatus::kOk)
    startup_fail(std::string("bad answer to 'read firmware version': ") + to_string(s));

  AtiCanCalibrationReader reader(options_.base);
  (void)encode_ati_request(options_.base, AtiCanOpcode::kReadCountsPerUnit, req);
  f = startup_query(req, AtiCanOpcode::kReadCountsPerUnit, "read counts per unit");
  if (const AtiCanStatus s = reader.on_counts_frame(f); s != AtiCanStatus::kOk)
    startup_fail(std::string("bad answer to 'read counts per unit': ") + to_string(s));

  for (std::uint8_t row = 0; row < 6; ++row) startup_matrix_row(row, reader);
  if (const AtiCanStatus s = reader.get(calibration_); s != AtiCanStatus::kOk)
    startup_fail(std::string("calibration incomplete: ") + to_string(s));

  const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(calibration_.M);
  const auto& sv = svd.singularValues();
  if (!(sv[5] > 0.0) || !(sv[0] / sv[5] <= options_.max_condition_number))
    startup_fail("calibration matrix is singular or ill-conditioned (cond " + std::to_string(sv[0] / sv[5]) +
                 ", limit " + std::to_string(options_.max_condition_number) + ")");

  startup_drain();
  assembler_.reset();
  outstanding_polls_ = 0;
  cycles_since_sample_ = 0;
  have_new_ = false;
  bus_off_ = false;
  started_ = true;
}

void AtiCanFtPort::request_bias(std::uint32_t n_samples) noexcept {
  bias_remaining_ = n_samples;
  bias_n_ = n_samples;
  bias_sum_ = {};
}

void AtiCanFtPort::on_complete_sample(std::int64_t t_ns) noexcept {
  const AtiCanSample& s = assembler_.sample();
  latest_status_ = decode_ati_can_status(s.status);
  bus_off_ = false;  // the bus carries frames again
  if (outstanding_polls_ > 0) {
    --outstanding_polls_;
    ++can_counters_.answered;
  } else {
    ++can_counters_.unsolicited;
  }
  if (latest_status_.any_error) {
    ++can_counters_.status_errors;
    return;
  }
  if (bias_remaining_ > 0) {
    for (std::size_t i = 0; i < 6; ++i) bias_sum_[i] += static_cast<double>(s.gauges[i]);
    if (--bias_remaining_ == 0)
      for (std::size_t i = 0; i < 6; ++i) bias_gauges_[i] = bias_sum_[i] / static_cast<double>(bias_n_);
  }
  if (have_new_) ++can_counters_.superseded;
  have_new_ = true;
  new_sample_ = s;
  new_t_ns_ = t_ns;
}

control::LinkStatus AtiCanFtPort::read(control::FtMeasurement& out) noexcept {
  using control::LinkStatus;
  if (!started_) return LinkStatus::kError;
  have_new_ = false;
  bool transport_failed = false;

  // 1. Drain (bounded).
  CanRxFrame rx;
  for (std::uint32_t i = 0; i < options_.max_frames_per_cycle; ++i) {
    const CanIoStatus s = bus_.receive(rx);
    if (s == CanIoStatus::kNoData) break;
    if (s == CanIoStatus::kError) {
      ++counters_.transport_errors;
      transport_failed = true;
      break;
    }
    if (s == CanIoStatus::kDropped) continue;
    if (s == CanIoStatus::kErrorFrame) {
      ++can_counters_.error_frames;
      last_error_ = rx.error;
      if (rx.error.bus_off) {
        ++can_counters_.bus_off_events;
        bus_off_ = true;
      }
      if (rx.error.restarted) bus_off_ = false;
      if (rx.error.error_warning || rx.error.error_passive) ++can_counters_.controller_warnings;
      continue;
    }
    switch (assembler_.on_frame(rx.frame)) {
      case AtiAssembleResult::kSample: on_complete_sample(rx.t_ns); break;
      case AtiAssembleResult::kFirstHalf: break;
      case AtiAssembleResult::kRestarted: ++can_counters_.incomplete; break;
      case AtiAssembleResult::kOrphan: ++counters_.out_of_order; break;
      case AtiAssembleResult::kBadDlc: ++counters_.malformed; break;
      case AtiAssembleResult::kIgnored:
        // Our own request echoed (dlc 0 on the SG id) is harmless; other ids of this sensor
        // (late start-up answers) and foreign ids (no filter) are counted.
        if (!(rx.frame.id == poll_.id && rx.frame.dlc == 0)) ++counters_.foreign;
        break;
    }
  }

  // 2. Polls not answered within their cycle.
  counters_.lost += outstanding_polls_;
  outstanding_polls_ = 0;

  // 3. The newest sample.
  if (have_new_) {
    control::FtMeasurement m;
    if (ati_can_to_measurement(calibration_, new_sample_, bias_gauges_, m) == AtiCanStatus::kOk) {
      m.t_ns = new_t_ns_;
      m.sequence = ++sequence_;
      out = m;
      ++counters_.received;
      if (m.saturated) ++can_counters_.saturated_samples;
      cycles_since_sample_ = 0;
    } else {
      ++counters_.malformed;  // unreachable after a validated start-up
      have_new_ = false;
    }
  }
  if (!have_new_ && cycles_since_sample_ < 0xFFFFFFFFU) ++cycles_since_sample_;

  // 4. The next poll.
  const CanIoStatus sent = bus_.send(poll_);
  if (sent == CanIoStatus::kOk) {
    ++can_counters_.polls_sent;
    ++outstanding_polls_;
  } else {
    ++can_counters_.poll_send_failed;
    if (sent == CanIoStatus::kError) {
      ++counters_.transport_errors;
      transport_failed = true;
    }
  }

  const bool stale = cycles_since_sample_ >= options_.stale_cycles;
  if (stale) ++counters_.stale_cycles;
  if (transport_failed || bus_off_) return LinkStatus::kError;
  if (have_new_) return LinkStatus::kOk;
  if (stale) return LinkStatus::kLost;
  return LinkStatus::kNoData;
}

}  // namespace dualarm::drivers
