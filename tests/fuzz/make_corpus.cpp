// Writes the seed corpora of the fuzz targets: valid packets, streams and files made with the
// real encoders (and the shipped config files), plus a few malformed ones of each kind.
// Usage: dualarm_fuzz_make_corpus <source dir> <output dir>   (docs/fuzzing.md; the output is
// committed as tests/fuzz/corpus/). Deterministic: the same sources give the same bytes.
#include <dualarm/config/object.hpp>
#include <dualarm/config/robot_config.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/drivers/ati_can.hpp>
#include <dualarm/drivers/ati_rdt.hpp>
#include <dualarm/drivers/hsc_protocol.hpp>
#include <dualarm/drivers/skeleton_layouts.hpp>
#include <dualarm/drivers/skeleton_protocol.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace dualarm::drivers;
using Bytes = std::vector<std::uint8_t>;

fs::path g_out;

void write(const std::string& target, const std::string& name, const Bytes& b) {
  const fs::path dir = g_out / target;
  fs::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
void write_text(const std::string& target, const std::string& name, const std::string& s) {
  write(target, name, Bytes(s.begin(), s.end()));
}
std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string s(static_cast<std::size_t>(fs::file_size(p)), '\0');
  in.read(s.data(), static_cast<std::streamsize>(s.size()));
  if (!in) {
    std::fprintf(stderr, "make_corpus: cannot read %s\n", p.c_str());
    std::exit(1);
  }
  return s;
}
std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto k = s.find(from);
  if (k == std::string::npos) {
    std::fprintf(stderr, "make_corpus: '%s' not found\n", from.c_str());
    std::exit(1);
  }
  return s.replace(k, from.size(), to);
}

void put8(Bytes& b, unsigned v) { b.push_back(static_cast<std::uint8_t>(v)); }
void put16(Bytes& b, unsigned v) {
  put8(b, (v >> 8) & 0xFFU);
  put8(b, v & 0xFFU);
}
void put32(Bytes& b, std::uint32_t v) {
  put16(b, v >> 16);
  put16(b, v & 0xFFFFU);
}
void put_f64(Bytes& b, double d) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &d, sizeof d);
  put32(b, static_cast<std::uint32_t>(bits >> 32));
  put32(b, static_cast<std::uint32_t>(bits));
}
void put_le32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void recrc(Bytes& b) { put_le32(b.data() + b.size() - 4, crc32_iso_hdlc({b.data(), b.size() - 4})); }

Bytes command(std::uint32_t seq, std::uint32_t flags, double dq_scale) {
  HscCommand c;
  c.sequence = seq;
  c.flags = flags;
  if (flags != 0)
    for (int j = 0; j < kHscJoints; ++j) c.dq_rad[static_cast<std::size_t>(j)] = dq_scale * (j - 7);
  Bytes b(kHscCommandSize);
  if (encode_command(c, b) != HscStatus::kOk) std::exit(1);
  return b;
}
Bytes state(std::uint32_t echoed, std::uint32_t robot_seq, std::uint32_t status) {
  HscState s;
  s.echoed_sequence = echoed;
  s.robot_sequence = robot_seq;
  s.status = status;
  s.alarm_code = (status & kHscStatusError) != 0 ? 4100 : 0;
  for (int j = 0; j < kHscJoints; ++j) {
    s.q_rad[static_cast<std::size_t>(j)] = 0.1 * j - 0.5;
    s.applied_dq_rad[static_cast<std::size_t>(j)] = 1e-5 * j;
  }
  Bytes b(kHscStateSize);
  if (encode_state(s, b) != HscStatus::kOk) std::exit(1);
  return b;
}

void hsc() {
  write("hsc", "valid_command_motion.bin", command(7, kHscFlagMotion, 1e-4));
  write("hsc", "valid_command_keep_alive.bin", command(0, 0, 0.0));
  write("hsc", "valid_command_session_start.bin", command(0xFFFFFFFFU, kHscFlagMotion | kHscFlagSessionStart, 2e-5));
  write("hsc", "valid_command_stop.bin", command(1000, kHscFlagStop, 0.0));
  write("hsc", "valid_state.bin", state(7, 99, kHscStatusServoOn | kHscStatusHscActive));
  write("hsc", "valid_state_alarm.bin", state(8, 0, kHscStatusServoOn | kHscStatusError | kHscStatusHold));
  Bytes b = command(1, kHscFlagMotion, 1e-4);
  write("hsc", "truncated_header.bin", Bytes(b.begin(), b.begin() + 11));
  write("hsc", "truncated_command.bin", Bytes(b.begin(), b.end() - 1));
  Bytes bad = b;
  bad[0] ^= 0x01;
  write("hsc", "bad_magic.bin", bad);
  bad = b;
  bad[4] = 2;
  recrc(bad);
  write("hsc", "bad_version.bin", bad);
  bad = b;
  bad[6] = 3;
  recrc(bad);
  write("hsc", "bad_type.bin", bad);
  bad = b;
  bad[8] = 0x10;
  recrc(bad);
  write("hsc", "bad_length_field.bin", bad);
  bad = b;
  bad[60] ^= 0x40;
  write("hsc", "bad_checksum.bin", bad);
  bad = b;
  bad[10] = 1;
  recrc(bad);
  write("hsc", "reserved_header.bin", bad);
  bad = b;
  bad[16 + 3] = 0x80;  // flag bit 31
  recrc(bad);
  write("hsc", "reserved_flag.bin", bad);
  bad = command(2, 0, 0.0);
  bad[20 + 8 * 3 + 7] = 0x3F;  // dq[3] = 0.0078125 in a keep-alive
  recrc(bad);
  write("hsc", "keep_alive_nonzero.bin", bad);
  bad = b;
  for (int k = 0; k < 8; ++k) bad[static_cast<std::size_t>(20 + 8 * 5 + k)] = 0xFF;  // NaN
  recrc(bad);
  write("hsc", "non_finite_command.bin", bad);
  Bytes s = state(3, 4, 0);
  s[20 + 1] = 0x01;  // status bit 8
  recrc(s);
  write("hsc", "reserved_status.bin", s);
  s = state(3, 4, 0);
  for (int k = 0; k < 8; ++k) s[static_cast<std::size_t>(148 + k)] = k == 7 ? 0x7F : (k == 6 ? 0xF0 : 0x00);  // +Inf
  recrc(s);
  write("hsc", "non_finite_state.bin", s);
  Bytes both = b;
  both.insert(both.end(), s.begin(), s.end());
  write("hsc", "two_packets.bin", both);
}

// fuzz_hsc_session ops: op % 5 == 0 step (int8), 1 absolute (u32), 2 corrupt (where, mask),
// 3 end of cycle, 4 with op >> 3 == 0 reset, else next + 1; flags (op >> 5) % 4.
void hsc_session() {
  const auto header = [](unsigned max_jump_minus_1, unsigned loss, std::uint32_t start) {
    Bytes b;
    put8(b, max_jump_minus_1);
    put8(b, loss);
    put32(b, start);
    return b;
  };
  Bytes in_order = header(49, 20, 100);
  for (int k = 0; k < 40; ++k) {
    put8(in_order, 0);
    put8(in_order, 0);
    put8(in_order, 3);
  }
  write("hsc_session", "in_order.bin", in_order);

  Bytes mixed = header(9, 5, 0xFFFFFFF0U);  // wraps
  for (int k = 0; k < 30; ++k) {
    put8(mixed, 0);
    put8(mixed, static_cast<unsigned>(k % 7 == 3 ? 2 : (k % 11 == 5 ? 0xFF : 0)));  // gaps, duplicates
    if (k % 3 == 0) put8(mixed, 3);
  }
  put8(mixed, 2);  // a corrupted packet
  put8(mixed, 77);
  put8(mixed, 0x10);
  put8(mixed, 3);
  write("hsc_session", "gaps_duplicates_wrap.bin", mixed);

  Bytes jump = header(49, 20, 5);
  put8(jump, 0);
  put8(jump, 0);
  put8(jump, 1);
  put32(jump, 5000);  // a jump: the session is dropped
  put8(jump, 0);
  put8(jump, 0);
  put8(jump, 3);
  put8(jump, 4);  // reset
  put8(jump, 0);
  put8(jump, 0);
  put8(jump, 3);
  write("hsc_session", "jump_then_reset.bin", jump);

  Bytes loss = header(49, 3, 42);
  put8(loss, 9);
  put8(loss, 3);
  for (int k = 0; k < 5; ++k) put8(loss, 3);  // 3 missed cycles: lost
  put8(loss, 9);
  put8(loss, 3);
  write("hsc_session", "link_loss.bin", loss);

  Bytes old = header(49, 20, 1000);
  for (int k = 0; k < 10; ++k) {
    put8(old, 0);
    put8(old, 0);
  }
  put8(old, 0);
  put8(old, 0xF6);  // 10 back: old
  put8(old, 0x20);  // keep-alive flags, step 0
  put8(old, 0);
  put8(old, 3);
  write("hsc_session", "reordered.bin", old);
}

Bytes rdt_record(std::uint32_t seq, std::uint32_t status, std::int32_t base) {
  Bytes b;
  put32(b, seq);
  put32(b, seq * 4U);
  put32(b, status);
  for (int i = 0; i < 6; ++i) put32(b, static_cast<std::uint32_t>(base * (i + 1) - 2000000 * (i % 2)));
  return b;
}

// fuzz_rdt: u16 command, u32 count, u8 mode [f64 f64 scale if bit 0][u32 restart if bit 1]
// [u8 stale if bit 2], then ops: 0xFF end of cycle, 0xFE reset, 0x80 | len a datagram of len,
// anything else a 36-byte datagram.
void rdt() {
  const auto header = [](unsigned command, unsigned mode) {
    Bytes b;
    put16(b, command);
    put32(b, 0);
    put8(b, mode);
    return b;
  };
  Bytes s = header(0x0002, 0);
  for (std::uint32_t k = 0; k < 20; ++k) {
    put8(s, 0);
    const Bytes r = rdt_record(500 + k, 0, 1000 * static_cast<std::int32_t>(k));
    s.insert(s.end(), r.begin(), r.end());
    put8(s, 0xFF);
  }
  write("rdt", "in_order.bin", s);

  s = header(0x0042, 1 | 2 | 4);
  put_f64(s, 1000000.0);
  put_f64(s, 1000.0);
  put32(s, 100);  // restart threshold
  put8(s, 2);     // stale after 2 cycles
  const std::uint32_t seqs[] = {0xFFFFFFFEU, 0xFFFFFFFFU, 0, 3, 2, 2, 5000, 5001, 4};
  for (std::uint32_t q : seqs) {
    put8(s, 0);
    const Bytes r = rdt_record(q, q == 3 ? (1U << 17) : (q == 5000 ? (1U << 31) : 0), -77777);
    s.insert(s.end(), r.begin(), r.end());
  }
  put8(s, 0xFF);
  put8(s, 0xFF);
  put8(s, 0xFF);
  write("rdt", "wrap_gap_reorder_restart.bin", s);

  s = header(0x0000, 0);
  put8(s, 0x80 | 35);
  for (int k = 0; k < 35; ++k) put8(s, static_cast<unsigned>(k));
  put8(s, 0x80 | 37);
  for (int k = 0; k < 37; ++k) put8(s, static_cast<unsigned>(k));
  put8(s, 0x80);
  put8(s, 0xFE);
  put8(s, 0);
  const Bytes r = rdt_record(1, 0, 0x7FFFFFFF / 6);
  s.insert(s.end(), r.begin(), r.end());
  write("rdt", "bad_lengths_then_reset.bin", s);

  s = header(0x0002, 0);  // requests, as the sensor side receives them
  for (const unsigned command : {0x0002U, 0x0042U, 0x0000U, 0x0003U}) {
    put8(s, 0x80 | 8);
    put16(s, command == 0x0003U ? 0x1235U : 0x1234U);
    put16(s, command);
    put32(s, command == 0x0002U ? 0U : 10U);
  }
  write("rdt", "sensor_side_requests.bin", s);

  s = header(0x1234, 1);  // an unknown command and its own scale
  put_f64(s, 1000.0);
  put_f64(s, 0.5);
  put8(s, 0);
  const Bytes big = rdt_record(9, 0, 0x7FFFFFFF / 6);
  s.insert(s.end(), big.begin(), big.end());
  write("rdt", "own_scale.bin", s);
}

void put_frame(Bytes& b, std::uint32_t id, unsigned dlc, unsigned aux, const std::array<std::uint8_t, 8>& d) {
  put16(b, id);
  put8(b, dlc);
  put8(b, aux);
  for (std::uint8_t x : d) put8(b, x);
}
std::array<std::uint8_t, 8> f32x2(float a, float c) {
  std::array<std::uint8_t, 8> d{};
  std::uint32_t u = 0, v = 0;
  std::memcpy(&u, &a, 4);
  std::memcpy(&v, &c, 4);
  for (int i = 0; i < 4; ++i) {
    d[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(u >> (24 - 8 * i));
    d[static_cast<std::size_t>(4 + i)] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
  }
  return d;
}
std::array<std::uint8_t, 8> sg(unsigned status, int a, int b, int c) {
  const auto u = [](int x) { return static_cast<std::uint16_t>(static_cast<std::int16_t>(x)); };
  return {static_cast<std::uint8_t>(status >> 8), static_cast<std::uint8_t>(status),
          static_cast<std::uint8_t>(u(a) >> 8),   static_cast<std::uint8_t>(u(a)),
          static_cast<std::uint8_t>(u(b) >> 8),   static_cast<std::uint8_t>(u(b)),
          static_cast<std::uint8_t>(u(c) >> 8),   static_cast<std::uint8_t>(u(c))};
}
std::array<std::uint8_t, 8> sg2(int a, int b, int c) {
  const auto u = [](int x) { return static_cast<std::uint16_t>(static_cast<std::int16_t>(x)); };
  return {static_cast<std::uint8_t>(u(a) >> 8),
          static_cast<std::uint8_t>(u(a)),
          static_cast<std::uint8_t>(u(b) >> 8),
          static_cast<std::uint8_t>(u(b)),
          static_cast<std::uint8_t>(u(c) >> 8),
          static_cast<std::uint8_t>(u(c)),
          0,
          0};
}

// fuzz_ati_can: u8 base, u8 u8 u8 request (base, opcode, row), u8 bias flag [6 x (i16, u8)],
// then 12-byte frames: u16 id, u8 dlc, u8 aux (row = aux % 8), 8 data bytes.
void ati_can() {
  const unsigned base = kAtiCanDefaultBase;
  const auto header = [](unsigned b, bool with_bias) {
    Bytes h;
    put8(h, b);
    put8(h, b);
    put8(h, 0x2);
    put8(h, 3);
    put8(h, with_bias ? 1 : 0);
    if (with_bias)
      for (int i = 0; i < 6; ++i) {
        put16(h, static_cast<unsigned>(static_cast<std::uint16_t>(static_cast<std::int16_t>(100 * i - 250))));
        put8(h, 128);
      }
    return h;
  };
  const auto id = [](unsigned b, AtiCanOpcode op) { return ati_can_id(static_cast<std::uint8_t>(b), op); };

  Bytes s = header(base, true);
  for (unsigned row = 0; row < 6; ++row) {
    put_frame(s, id(base, AtiCanOpcode::kReadMatrix), 1, row, {static_cast<std::uint8_t>(row), 0, 0, 0, 0, 0, 0, 0});
    put_frame(s, id(base, AtiCanOpcode::kReadMatrix), 8, row, f32x2(1.5F * static_cast<float>(row), -0.25F));
    put_frame(s, id(base, AtiCanOpcode::kMatrixColumns23), 8, row, f32x2(0.125F, 3.0F));
    put_frame(s, id(base, AtiCanOpcode::kMatrixColumns45), 8, row, f32x2(-2.0F, 1e-3F * static_cast<float>(row)));
  }
  put_frame(s, id(base, AtiCanOpcode::kReadCountsPerUnit), 8, 0, {0, 0, 0, 16, 0, 0, 1, 0});
  for (int k = 0; k < 6; ++k) {
    put_frame(s, id(base, AtiCanOpcode::kReadSg), 0, 0, {});
    put_frame(s, id(base, AtiCanOpcode::kReadSg), 8, 0, sg(0, 100 * k, -200 * k, 300));
    put_frame(s, id(base, AtiCanOpcode::kReadSgSecond), 6, 0, sg2(-1, 2 * k, 32767));
  }
  write("ati_can", "calibration_then_samples.bin", s);

  s = header(0x7F, false);
  const unsigned b7 = 0x7F;
  put_frame(s, id(b7, AtiCanOpcode::kReadSgSecond), 6, 0, sg2(1, 2, 3));        // orphan
  put_frame(s, id(b7, AtiCanOpcode::kReadSg), 8, 0, sg(0x8000, -32768, 0, 1));  // first half
  put_frame(s, id(b7, AtiCanOpcode::kReadSg), 8, 0, sg(0, 5, 6, 7));            // restart
  put_frame(s, id(b7, AtiCanOpcode::kReadSgSecond), 6, 0, sg2(8, 9, 10));       // sample
  put_frame(s, id(b7, AtiCanOpcode::kReadSg), 8, 0, sg(0, 1, 1, 1));
  put_frame(s, id(b7, AtiCanOpcode::kReadSgSecond), 5, 0, sg2(1, 1, 1));  // bad dlc
  put_frame(s, id(b7, AtiCanOpcode::kReadSgSecond), 6, 0, sg2(1, 1, 1));  // orphan
  put_frame(s, id(0x20, AtiCanOpcode::kReadSg), 8, 0, sg(0, 1, 1, 1));    // other sensor
  put_frame(s, id(b7, AtiCanOpcode::kReadSg), 9, 0, sg(0, 1, 1, 1));      // dlc 9
  write("ati_can", "assembler_ordering.bin", s);

  s = header(0x21, false);
  put_frame(s, id(0x21, AtiCanOpcode::kReadSerial), 8, 0, {'F', 'T', '1', '2', '3', '4', '5', '6'});
  put_frame(s, id(0x21, AtiCanOpcode::kReadSerial), 7, 0, {'F', 'T', '1', '2', '3', '4', '5', 0});
  put_frame(s, id(0x21, AtiCanOpcode::kReadFirmware), 4, 0, {2, 1, 0x01, 0x2C, 0, 0, 0, 0});
  put_frame(s, id(0x21, AtiCanOpcode::kReadFirmware), 8, 0, {2, 1, 0x01, 0x2C, 0, 0, 0, 0});
  put_frame(s, id(0x21, AtiCanOpcode::kReadCountsPerUnit), 8, 0, {0, 0, 0, 0, 0, 0, 1, 0});  // zero counts
  put_frame(s, id(0x21, AtiCanOpcode::kReadMatrix), 8, 6, f32x2(1.0F, 2.0F));                // row 6
  put_frame(s, id(0x21, AtiCanOpcode::kMatrixColumns23), 8, 1,
            f32x2(std::numeric_limits<float>::quiet_NaN(), 2.0F));                  // NaN
  put_frame(s, id(0x21, AtiCanOpcode::kMatrixColumns45), 7, 1, f32x2(1.0F, 2.0F));  // dlc 7
  put_frame(s, 0x7FF, 8, 0, {});
  write("ati_can", "serial_firmware_bad_calibration.bin", s);

  // Huge calibration coefficients with gauges at both limits.
  s = header(0x00, true);
  for (unsigned row = 0; row < 6; ++row) {
    put_frame(s, id(0, AtiCanOpcode::kReadMatrix), 8, row, f32x2(3.0e38F, -3.0e38F));
    put_frame(s, id(0, AtiCanOpcode::kMatrixColumns23), 8, row, f32x2(3.0e38F, 3.0e38F));
    put_frame(s, id(0, AtiCanOpcode::kMatrixColumns45), 8, row, f32x2(-3.0e38F, 1e-38F));
  }
  put_frame(s, id(0, AtiCanOpcode::kReadCountsPerUnit), 8, 0, {0, 0, 0, 1, 0xFF, 0xFF, 0xFF, 0xFF});
  put_frame(s, id(0, AtiCanOpcode::kReadSg), 8, 0, sg(0xFFFF, 32767, -32768, 32767));
  put_frame(s, id(0, AtiCanOpcode::kReadSgSecond), 6, 0, sg2(-32768, 32767, -32768));
  write("ati_can", "extreme_calibration.bin", s);
}

void configs(const fs::path& src) {
  const std::string sda10 = read_text(src / "config/robots/sda10.yaml");
  write_text("robot_config", "valid_sda10.yaml", sda10);
  write_text("robot_config", "valid_builtin.yaml", dualarm::config::robot_to_yaml(dualarm::control::sda10_params()));
  write_text("robot_config", "valid_quaternion_tool.yaml",
             replaced(sda10, "rpy_deg: [0, 0, 0]", "quaternion_wxyz: [0.7071067811865476, 0, 0, 0.7071067811865476]"));
  write_text("robot_config", "bad_axis.yaml", replaced(sda10, "axis: [0, 0, 1]", "axis: [0, 0, 2]"));
  write_text("robot_config", "bad_syntax.yaml", replaced(sda10, "axis: [0, 0, 1]", "axis: [0, 0, 1"));
  write_text("robot_config", "bad_quoted_number.yaml", replaced(sda10, "axis: [0, 0, 1]", "axis: [0, \"0\", 1]"));
  write_text("robot_config", "bad_unknown_key.yaml", replaced(sda10, "name: motoman_sda10", "name: x\nextra: 1"));
  write_text("robot_config", "bad_truncated.yaml", sda10.substr(0, sda10.size() / 2));

  for (const auto& e : fs::directory_iterator(src / "config/objects")) {
    if (e.path().extension() != ".yaml") continue;
    write_text("object_config", "valid_" + e.path().filename().string(), read_text(e.path()));
  }
  using namespace dualarm::config;
  write_text("object_config", "valid_tub_with_plate.yaml", object_to_yaml(with_plate(built_in_object("plastic_tub"))));
  write_text("object_config", "valid_cooler_with_ball.yaml",
             object_to_yaml(with_loose_ball(built_in_object("cooler"))));
  const std::string ex = read_text(src / "config/objects/example.yaml");
  write_text("object_config", "bad_normal.yaml", replaced(ex, "normal: [0, 1, 0]", "normal: [0, 2, 0]"));
  write_text("object_config", "bad_curve.yaml", replaced(ex, "[0.005, 20]", "[0.001, 20]"));
  write_text("object_config", "bad_nan.yaml", replaced(ex, "mass_kg: 0.45", "mass_kg: .nan"));
  write_text("object_config", "bad_duplicate_key.yaml",
             replaced(ex, "friction_mu: 0.7", "friction_mu: 0.7\nfriction_mu: 0.8"));
  write_text("object_config", "bad_top_level.yaml", "- [1, 2]\n- {a: b}\n");

  const std::string target = read_text(src / "config/targets/default.yaml");
  write_text("target_config", "valid_default.yaml", target);
  write_text("target_config", "valid_rpy.yaml",
             "left:\n  position: [0.8, 0.2, 1.3]\n  rpy_deg: [-90, 0, 180]\n"
             "right:\n  position: [0.8, -0.2, 1.3]\n  rpy_deg: [90, 0, 180]\n");
  write_text("target_config", "bad_non_unit_quaternion.yaml",
             "left:\n  position: [0.8, 0.2, 1.3]\n  quaternion_wxyz: [0, 0, 0.7, 0.7]\n"
             "right:\n  position: [0.8, -0.2, 1.3]\n  rpy_deg: [90, 0, 180]\n");
  write_text("target_config", "bad_missing_side.yaml", "left:\n  position: [0.8, 0.2, 1.3]\n  rpy_deg: [0, 0, 0]\n");
  write_text("target_config", "bad_both_rotations.yaml",
             "left: {position: [0, 0, 0], rpy_deg: [0, 0, 0], quaternion_wxyz: [1, 0, 0, 0]}\n"
             "right: {position: [0, 0, 0], rpy_deg: [0, 0, 0]}\n");
}

}  // namespace

// fuzz_skeleton: one datagram. A valid frame in every joint set (made with the layouts' inverse
// mapping from a plausible canonical frame), then one datagram per decode error code.
Bytes skeleton_datagram(SkeletonJointSet set, std::uint32_t seq) {
  dualarm::control::SkeletonFrame f;
  for (std::size_t j = 0; j < f.p_KJ_K.size(); ++j) {
    const double v = static_cast<double>(j);
    f.p_KJ_K[j] = dualarm::control::Vector3d(0.02 * v - 0.15, 1.6 - 0.1 * v, 2.4 + 0.01 * v);
    f.confidence[j] = j % 4 == 0 ? 0.5 : 1.0;
  }
  f.sequence = seq;
  f.body_id = 1;
  f.t_capture_ns = 1'000'000'000;
  SkeletonDatagram d;
  if (!canonical_to_skeleton(f, set, d)) std::exit(1);
  d.send_ns = 1'040'000'000;
  Bytes b(kSkeletonMaxDatagramSize);
  std::size_t n = 0;
  if (encode_skeleton(d, b, n) != SkeletonStatus::kOk) std::exit(1);
  b.resize(n);
  return b;
}

void skeleton() {
  write("skeleton", "valid_canonical.bin", skeleton_datagram(SkeletonJointSet::kCanonical, 7));
  write("skeleton", "valid_kinect_v2.bin", skeleton_datagram(SkeletonJointSet::kKinectV2, 8));
  write("skeleton", "valid_azure_kinect.bin", skeleton_datagram(SkeletonJointSet::kAzureKinect, 9));
  write("skeleton", "valid_mediapipe_pose.bin", skeleton_datagram(SkeletonJointSet::kMediaPipePose, 0xFFFFFFFFU));
  write("skeleton", "valid_openni_nite.bin", skeleton_datagram(SkeletonJointSet::kOpenNiNite, 0));
  const Bytes good = skeleton_datagram(SkeletonJointSet::kCanonical, 7);
  write("skeleton", "too_short.bin", Bytes(good.begin(), good.begin() + 35));
  Bytes b = good;
  b[0] = 'X';
  write("skeleton", "bad_magic.bin", b);
  b = good;
  b[4] = 2;
  recrc(b);
  write("skeleton", "bad_version.bin", b);
  b = good;
  b[6] = 9;
  recrc(b);
  write("skeleton", "unknown_joint_set.bin", b);
  b = good;
  b[6] = 1;  // kinect_v2 with 16 joints
  recrc(b);
  write("skeleton", "count_mismatch.bin", b);
  b = good;
  b.push_back(0);
  recrc(b);
  write("skeleton", "size_mismatch.bin", b);
  b = good;
  b[60] ^= 0x04;
  write("skeleton", "bad_checksum.bin", b);
  b = good;
  b[10] = 1;
  recrc(b);
  write("skeleton", "reserved_flags.bin", b);
  b = good;
  put_le32(b.data() + 36 + 16 * 3 + 4, 0x7FC00000U);  // joint 3's y = NaN
  recrc(b);
  write("skeleton", "non_finite.bin", b);
  b = good;
  put_le32(b.data() + 36 + 16 * 5 + 12, 0x3F900000U);  // joint 5's confidence = 1.125
  recrc(b);
  write("skeleton", "bad_confidence.bin", b);
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <source dir> <output dir>\n", argv[0]);
    return 2;
  }
  g_out = argv[2];
  hsc();
  hsc_session();
  rdt();
  ati_can();
  skeleton();
  configs(argv[1]);
  std::printf("make_corpus: wrote %s\n", g_out.c_str());
  return 0;
}
