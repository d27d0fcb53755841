// `dualarm run`: the run configuration (good files, every kind of bad field named, unknown keys,
// the shipped example) and the start-up checks against hostsim's servers on loopback, ticking on
// their own threads as the robot and the sensors would. No hardware: a test camera stands in
// for V4L2 except where the missing camera is the point.
#include <dualarm/config/robot_config.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/drivers/udp.hpp>
#include <dualarm/tools/cli.hpp>
#include <dualarm/firmware/run.hpp>
#include <dualarm/firmware/run_config.hpp>
#include <dualarm/hostsim/grasp_world.hpp>
#include <dualarm/hostsim/hsc_bridge.hpp>
#include <dualarm/hostsim/periodic_thread.hpp>
#include <dualarm/hostsim/rdt_server.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace dualarm::firmware {
using namespace dualarm::tools;
namespace {

namespace fs = std::filesystem;

std::string temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("dualarm_test_run_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d.string();
}

void write(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

const char* kCalibration = R"(image_width: 640
image_height: 480
camera_matrix: {rows: 3, cols: 3, data: [600, 0, 319.5, 0, 600, 239.5, 0, 0, 1]}
distortion_model: plumb_bob
distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}
)";

struct Endpoints {
  std::string hsc = "127.0.0.1:9", ft_left = "127.0.0.1:9", ft_right = "127.0.0.1:9";
  std::string camera_left = "/dev/video0", camera_right = "/dev/video2";
  std::string realtime = "  priority: 80\n  enforce: false\n  lock_memory: false\n";
  int ft_timeout_ms = 300, link_timeout_ms = 300;
};

// A complete configuration in a temporary directory (with its calibration files). @return its path.
std::string write_config(const Endpoints& e, const std::string& name = "dualarm.yaml") {
  const std::string dir = temp_dir();
  write(dir + "/left.yaml", kCalibration);
  write(dir + "/right.yaml", kCalibration);
  std::string y;
  y.append("robot:\n  model: builtin\n  hsc:\n    loss_cycles: 100\n    address: ")
      .append(e.hsc)
      .append("\n    link_timeout_ms: ")
      .append(std::to_string(e.link_timeout_ms))
      .append("\n");
  y.append("ft:\n  transport: rdt\n  timeout_ms: ").append(std::to_string(e.ft_timeout_ms)).append("\n");
  y.append("  left: {address: ").append(e.ft_left).append("}\n  right: {address: ").append(e.ft_right).append("}\n");
  y.append("cameras:\n  left: {device: ").append(e.camera_left).append(", calibration: left.yaml}\n");
  y.append("  right: {device: ").append(e.camera_right).append(", calibration: right.yaml}\n");
  y.append("skeleton:\n  port: 0\n  bind: 127.0.0.1\n  source: 127.0.0.1\n");
  y.append("object:\n  name: cardboard_box\n");
  y.append("realtime:\n").append(e.realtime);
  const std::string path = dir + "/" + name;
  write(path, y);
  return path;
}

// The error of loading `text` (as dualarm.yaml), or "" if it loaded.
std::string load_error(const std::string& text) {
  try {
    (void)parse_run_config(text, "dualarm.yaml");
  } catch (const config::ConfigLoadError& err) {
    return err.what();
  }
  return "";
}

const char* kGood = R"(robot:
  hsc: {address: "10.0.0.2:50240", local_port: 50241, link_timeout_ms: 500}
ft:
  transport: can
  left: {interface: can0, base_id: 0x21, mount_z_m: 0.02, mount_yaw_deg: 90, tool_mass_kg: 0.3, tool_com_m: [0.01, 0, 0.04]}
  right: {interface: can1}
cameras:
  left: {device: /dev/video0, calibration: /etc/dualarm/left.yaml, width: 1280, height: 720, fps: 60}
  right: {device: /dev/video2, calibration: right.yaml}
skeleton: {port: 50301, source: "10.0.0.9:7000", stale_ms: 100}
object: {file: objects/box.yaml, tags: tags/box.yaml}
realtime: {priority: 90, cpu: 3, enforce: false, lock_memory: false, wake_budget_p99_us: 50, wake_budget_max_us: 250}
log: {csv: telemetry.csv}
supervisor: {locate_timeout_s: 20}
teleop: {rpy_BK_deg: [0, 0, 90], scale: 0.5}
)";

TEST(RunConfig, AGoodFileLoadsEveryField) {
  const RunConfig c = parse_run_config(kGood, "dualarm.yaml", "/etc/dualarm");
  EXPECT_EQ(c.robot_model, "");
  EXPECT_EQ(c.hsc.address, "10.0.0.2:50240");
  EXPECT_EQ(c.hsc.local_port, 50241);
  EXPECT_EQ(c.hsc.link_timeout_ms, 500);
  EXPECT_EQ(c.ft.transport, "can");
  EXPECT_EQ(c.ft.sensors[0].interface_name, "can0");
  EXPECT_EQ(c.ft.sensors[0].base_id, 0x21);
  EXPECT_EQ(c.ft.sensors[1].base_id, 0x20);  // the default
  EXPECT_DOUBLE_EQ(c.ft.sensors[0].mount_z_m, 0.02);
  EXPECT_DOUBLE_EQ(c.ft.sensors[0].mount_yaw_deg, 90.0);
  EXPECT_DOUBLE_EQ(c.ft.sensors[0].tool_mass_kg, 0.3);
  EXPECT_TRUE(c.ft.sensors[0].p_SCm_S.isApprox(control::Vector3d(0.01, 0.0, 0.04)));
  // The right sensor: the simulator's mount and pad (the defaults).
  EXPECT_DOUBLE_EQ(c.ft.sensors[1].mount_z_m, RunFtSensorConfig{}.mount_z_m);
  EXPECT_DOUBLE_EQ(c.ft.sensors[1].tool_mass_kg, hostsim::FtSensorParams{}.tool_mass_kg);
  EXPECT_DOUBLE_EQ(c.ft.sensors[1].mount_z_m, hostsim::GraspWorldParams{}.sensor_offset_m);
  EXPECT_EQ(c.cameras[0].width, 1280);
  EXPECT_DOUBLE_EQ(c.cameras[0].fps, 60.0);
  EXPECT_EQ(c.cameras[0].calibration, "/etc/dualarm/left.yaml");
  EXPECT_EQ(c.cameras[1].calibration, "/etc/dualarm/right.yaml");  // relative to the file
  EXPECT_EQ(c.skeleton.port, 50301);
  EXPECT_EQ(c.skeleton.stale_ms, 100);
  EXPECT_EQ(c.object.file, "/etc/dualarm/objects/box.yaml");
  EXPECT_EQ(c.realtime.priority, 90);
  EXPECT_EQ(c.realtime.cpu, 3);
  EXPECT_FALSE(c.realtime.enforce);
  EXPECT_DOUBLE_EQ(c.realtime.wake_budget_p99_us, 50.0);
  EXPECT_DOUBLE_EQ(c.realtime.wake_budget_max_us, 250.0);
  EXPECT_EQ(c.log.csv, "/etc/dualarm/telemetry.csv");
  EXPECT_DOUBLE_EQ(c.supervisor.locate_timeout_s, 20.0);
  EXPECT_DOUBLE_EQ(c.supervisor.approach_timeout_s, control::SupervisorParams{}.approach_timeout_s);
  EXPECT_DOUBLE_EQ(c.teleop.scale, 0.5);
  // yaw 90 deg: x_K -> y_B
  EXPECT_NEAR(c.teleop.R_BK(1, 0), 1.0, 1e-12);
  EXPECT_NEAR(c.teleop.R_BK(0, 1), -1.0, 1e-12);
}

TEST(RunConfig, DefaultsWhereOptional) {
  const RunConfig c = parse_run_config(R"(robot: {hsc: {address: "127.0.0.1:1"}}
ft: {left: {address: 10.0.0.3}, right: {address: "10.0.0.4:49153"}}
cameras: {left: {device: /dev/video0, calibration: l.yaml}, right: {device: /dev/video1, calibration: r.yaml}}
skeleton: {source: 10.0.0.9}
object: {name: cooler}
)",
                                       "x.yaml");
  EXPECT_EQ(c.ft.transport, "rdt");
  EXPECT_EQ(c.realtime.priority, 80);
  EXPECT_TRUE(c.realtime.enforce);
  EXPECT_TRUE(c.realtime.lock_memory);
  EXPECT_DOUBLE_EQ(c.realtime.wake_budget_p99_us, 100.0);  // docs/realtime.md, "The budget"
  EXPECT_DOUBLE_EQ(c.realtime.wake_budget_max_us, 500.0);
  EXPECT_EQ(c.skeleton.port, 50300);
  EXPECT_EQ(c.hsc.link_timeout_ms, 2000);
  EXPECT_TRUE(c.log.csv.empty());
  EXPECT_TRUE(c.teleop.R_BK.isApprox(vision::TeleopParams{}.R_BK));
  EXPECT_EQ(c.grasp.g_B, config::GraspSettings{}.g_B);
  EXPECT_TRUE(c.grasp.auto_squeeze_gain);
  EXPECT_EQ(c.squeeze_setpoint_n, 20.0);  // as dualarm sim's missions
  EXPECT_EQ(c.squeeze_gain_m_s_n, 8e-4);
}

// The grasp section (gravity and the squeeze-gain rule) reaches the settings the factory uses.
TEST(RunConfig, TheGraspSettingsAreRead) {
  const RunConfig c = parse_run_config(R"(robot: {hsc: {address: "127.0.0.1:1"}}
ft: {left: {address: 10.0.0.3}, right: {address: 10.0.0.4}}
cameras: {left: {device: /dev/video0, calibration: l.yaml}, right: {device: /dev/video1, calibration: r.yaml}}
skeleton: {source: 10.0.0.9}
object: {name: cooler}
grasp: {gravity_m_s2: [0, 0.5, -9.79], squeeze_loop_gain_1_s: 8, auto_squeeze_gain: off, squeeze_setpoint_n: 25,
        squeeze_gain_m_s_n: 5.0e-4}
)",
                                       "x.yaml");
  EXPECT_EQ(c.grasp.g_B, control::Vector3d(0.0, 0.5, -9.79));
  EXPECT_EQ(c.grasp.squeeze_loop_gain_1_s, 8.0);
  EXPECT_FALSE(c.grasp.auto_squeeze_gain);
  EXPECT_EQ(c.squeeze_setpoint_n, 25.0);
  EXPECT_EQ(c.squeeze_gain_m_s_n, 5.0e-4);
}

TEST(RunConfig, EveryBadFieldIsNamedWithTheFile) {
  const std::string base = R"(robot: {hsc: {address: "127.0.0.1:1"}}
ft: {left: {address: 10.0.0.3}, right: {address: 10.0.0.4}}
cameras: {left: {device: /dev/video0, calibration: l.yaml}, right: {device: /dev/video1, calibration: r.yaml}}
skeleton: {source: 10.0.0.9}
object: {name: cooler}
)";
  ASSERT_EQ(load_error(base), "");
  struct Case {
    std::string from, to, expected;
  };
  const std::vector<Case> cases = {
      {"right: {address: 10.0.0.4}", "right: {address: \"10.0.0.4:port\"}",
       "dualarm.yaml: ft.right.address: '10.0.0.4:port' is not a host:port"},
      {"address: \"127.0.0.1:1\"", "address: 127.0.0.1",
       "dualarm.yaml: robot.hsc.address: '127.0.0.1' is not a host:port"},
      {"{name: cooler}", "{name: cooler, colour: red}", "dualarm.yaml: object.colour: unknown key"},
      {"{device: /dev/video0, calibration: l.yaml}", "{device: /dev/video0, calibration: l.yaml, fps: fast}",
       "dualarm.yaml: cameras.left.fps: 'fast' is not a finite number"},
      {"{device: /dev/video1, calibration: r.yaml}", "{device: /dev/video1}",
       "dualarm.yaml: cameras.right.calibration: required"},
      {"{source: 10.0.0.9}", "{source: 10.0.0.9, port: 70000}", "dualarm.yaml: skeleton.port: 70000 out of range"},
      {"ft: {", "ft: {transport: usb, ", "dualarm.yaml: ft.transport: 'usb': rdt or can"},
      {"{address: 10.0.0.3}", "{adress: 10.0.0.3}", "dualarm.yaml: ft.left.adress: unknown key"},
      {"{address: 10.0.0.3}", "{address: 10.0.0.3, tool_mass_kg: -0.1}",
       "dualarm.yaml: ft.left.tool_mass_kg: out of range [0, 10] kg"},
      {"{address: 10.0.0.4}", "{address: 10.0.0.4, mount_z_m: 0.5}",
       "dualarm.yaml: ft.right.mount_z_m: out of range [0, 0.3] m"},
      {"{address: 10.0.0.4}", "{address: 10.0.0.4, tool_com_m: [0, 0]}",
       "dualarm.yaml: ft.right.tool_com_m: expected three numbers"},
      {"{address: 10.0.0.4}", "{address: 10.0.0.4, mount_yaw_deg: .nan}", "dualarm.yaml: ft.right.mount_yaw_deg:"},
      {"{name: cooler}", "{name: cooler, file: c.yaml}", "dualarm.yaml: object: give exactly one of"},
      {"{name: cooler}", "{file: c.yaml}", "dualarm.yaml: object.tags: required with object.file"},
  };
  for (const Case& c : cases) {
    std::string text = base;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    const std::string err = load_error(text);
    EXPECT_NE(err.find(c.expected), std::string::npos) << "case " << c.to << ": got '" << err << "'";
  }
  // Appended sections.
  const std::vector<std::pair<std::string, std::string>> appended = {
      {"robto: {}\n", "dualarm.yaml: robto: unknown key (expected one of: robot, ft, cameras"},
      {"realtime: {priority: 120}\n", "dualarm.yaml: realtime.priority: 120 out of range [1, 99]"},
      {"realtime: {enforce: maybe}\n", "dualarm.yaml: realtime.enforce: 'maybe' is not true or false"},
      {"realtime: {cpu: two}\n", "dualarm.yaml: realtime.cpu: 'two' is not an integer"},
      {"realtime: {wake_budget_p99_us: 0}\n", "dualarm.yaml: realtime.wake_budget_p99_us: must be > 0"},
      {"realtime: {wake_budget_max_us: 2500}\n",
       "dualarm.yaml: realtime.wake_budget_max_us: must be below the 2000 us cycle period"},
      {"realtime: {wake_budget_p99_us: 200, wake_budget_max_us: 150}\n",
       "dualarm.yaml: realtime.wake_budget_max_us: below realtime.wake_budget_p99_us"},
      {"teleop: {R_BK: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}\n", "dualarm.yaml: teleop.R_BK: not a rotation"},
      {"teleop: {R_BK: [[1, 0, 0], [0, 1, 0]]}\n", "dualarm.yaml: teleop.R_BK: expected a 3x3 matrix"},
      {"teleop: {scale: -1}\n", "dualarm.yaml: teleop.scale: must be > 0"},
      {"supervisor: {locate_timeout: 3}\n", "dualarm.yaml: supervisor.locate_timeout: unknown key"},
      {"log: {csv: [a, b]}\n", "dualarm.yaml: log.csv: expected a scalar"},
      {"grasp: {gravity_m_s2: [0, 0, 0]}\n", "dualarm.yaml: grasp.gravity_m_s2: must be gravity in the base frame"},
      {"grasp: {squeeze_loop_gain_1_s: -1}\n", "dualarm.yaml: grasp.squeeze_loop_gain_1_s: must be > 0"},
      {"grasp: {gravity: 9.81}\n", "dualarm.yaml: grasp.gravity: unknown key"},
  };
  for (const auto& [extra, expected] : appended) {
    const std::string err = load_error(base + extra);
    EXPECT_NE(err.find(expected), std::string::npos) << "case " << extra << ": got '" << err << "'";
  }
  // A missing section, and a file that is not there.
  std::string no_cameras = base;
  no_cameras.erase(no_cameras.find("cameras:"), no_cameras.find("skeleton:") - no_cameras.find("cameras:"));
  EXPECT_NE(load_error(no_cameras).find("dualarm.yaml: cameras: required section"), std::string::npos)
      << load_error(no_cameras);
  try {
    (void)load_run_config("/nonexistent/dualarm.yaml");
    ADD_FAILURE() << "loaded a file that does not exist";
  } catch (const config::ConfigLoadError& err) {
    EXPECT_NE(std::string(err.what()).find("/nonexistent/dualarm.yaml: cannot be read"), std::string::npos)
        << err.what();
  }
}

TEST(RunConfig, TheShippedExampleLoads) {
  const std::string path = std::string(DUALARM_SOURCE_DIR) + "/config/run/example.yaml";
  const RunConfig c = load_run_config(path);
  EXPECT_EQ(c.hsc.address, "192.168.255.1:50240");
  EXPECT_EQ(c.hsc.interface_name, "eth1");
  EXPECT_EQ(c.hsc.loss_cycles, 20u);
  EXPECT_EQ(c.ft.transport, "rdt");
  EXPECT_EQ(c.ft.sensors[1].address, "192.168.1.11:49152");
  EXPECT_EQ(c.cameras[0].device, "/dev/video0");
  EXPECT_EQ(fs::path(c.cameras[0].calibration), fs::path(DUALARM_SOURCE_DIR) / "config/run/calibration/left.yaml");
  EXPECT_EQ(c.object.name, "cardboard_box");
  EXPECT_EQ(c.realtime.priority, 80);
  EXPECT_TRUE(c.realtime.enforce);
  EXPECT_TRUE(c.teleop.R_BK.isApprox(vision::TeleopParams{}.R_BK));
}

// ---------------------------------------------------------------------------------------------
// Start-up checks against the hostsim servers.

int run_command(std::vector<std::string> args, std::string* out) {
  std::string program = "dualarm";
  std::vector<char*> argv{program.data()};
  for (auto& a : args) argv.push_back(a.data());
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int rc = run_cli(static_cast<int>(argv.size()), argv.data());
  std::fflush(stdout);
  std::fflush(stderr);
  *out = ::testing::internal::GetCapturedStdout();
  out->append(::testing::internal::GetCapturedStderr());
  return rc;
}

// A camera that delivers a blank frame every 1/30 s.
class TestCamera final : public control::CameraSource {
 public:
  explicit TestCamera(const control::CameraIntrinsics& K) : K_(K) {}
  const control::CameraIntrinsics& intrinsics() const noexcept override { return K_; }
  control::CameraStatus grab(control::GrayFrame& out, std::int64_t) noexcept override {
    if (out.width != K_.width_px || out.height != K_.height_px) return control::CameraStatus::kWrongSize;
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
    out.t_ns = drivers::monotonic_ns();
    out.sequence = ++sequence_;
    return control::CameraStatus::kOk;
  }

 private:
  control::CameraIntrinsics K_;
  std::uint32_t sequence_ = 0;
};

// The robot and both F/T sensors on loopback, each on its own 2 ms thread.
struct Cell {
  control::DualArmModel model{control::sda10_params()};
  hostsim::SimulatedRobot robot{model, hostsim::PlantParams{}, model.q_home()};
  // 100 periods before loss, both ways: this host is not real-time (as the wire tests give it).
  hostsim::HscBridge bridge{robot, [] {
                              hostsim::HscBridgeConfig c;
                              c.session.loss_cycles = 100;
                              return c;
                            }()};
  std::array<std::unique_ptr<hostsim::RdtServer>, 2> ft{
      std::make_unique<hostsim::RdtServer>(hostsim::RdtServerConfig{}),
      std::make_unique<hostsim::RdtServer>(hostsim::RdtServerConfig{})};
  std::atomic<bool> ft_running[2] = {true, true};
  control::FtMeasurement truth{};
  hostsim::PeriodicThread robot_thread{[this](std::uint64_t) { bridge.tick(); }, 0.002};
  hostsim::PeriodicThread ft_thread{[this](std::uint64_t) {
                                      for (std::size_t a = 0; a < 2; ++a)
                                        if (ft_running[a].load()) ft[a]->tick(truth);
                                    },
                                    0.002};
  Cell() {
    truth.wrench_S << 0.0, 0.0, 0.0, 0.0, 0.0, -1.5;
    robot_thread.start();
    ft_thread.start();
  }
  ~Cell() {
    robot_thread.stop();
    ft_thread.stop();
  }
  Endpoints endpoints() const {
    Endpoints e;
    e.hsc = drivers::to_string(bridge.endpoint());
    e.ft_left = drivers::to_string(ft[0]->endpoint());
    e.ft_right = drivers::to_string(ft[1]->endpoint());
    return e;
  }
};

RunOptions test_options(bool check) {
  RunOptions o;
  o.check_only = check;
  o.progress = nullptr;
  o.open_camera = [](std::size_t, const RunCameraConfig&, const control::CameraIntrinsics& K) {
    return std::make_unique<TestCamera>(K);
  };
  return o;
}

// The status of the first step whose name starts with `prefix` ("" if there is none), and its detail.
std::string step_status(const RunReport& r, const std::string& prefix, std::string* detail = nullptr) {
  for (std::size_t i = 0; i < r.steps.size(); ++i) {
    if (r.steps[i].name.compare(0, prefix.size(), prefix) != 0) continue;
    if (detail != nullptr) *detail = r.steps[i].detail;
    return r.steps[i].status;
  }
  return "";
}

TEST(RunCheck, EverythingAnsweringPassesWithoutMotion) {
  Cell cell;
  const RunConfig cfg = load_run_config(write_config(cell.endpoints()));
  const RunReport r = run_executive(cfg, test_options(true));
  EXPECT_EQ(r.exit_code, kRunExitOk) << run_report_json(r);
  EXPECT_TRUE(r.refused.empty()) << r.refused;
  EXPECT_FALSE(r.cycled);
  for (const char* name : {"config", "robot model", "object", "ft.left (RDT", "ft.right (RDT", "cameras.left",
                           "cameras.right", "skeleton", "robot (HSC", "real-time"}) {
    std::string detail;
    const std::string status = step_status(r, name, &detail);
    EXPECT_TRUE(status == "ok" || status == "warning") << name << ": '" << status << "' " << detail;
  }
  // No tracker sends: a warning, not a refusal.
  EXPECT_EQ(step_status(r, "skeleton"), "warning");
  // The order of docs/run.md: the robot after the sensors, real-time last.
  ASSERT_GE(r.steps.size(), 10u);
  EXPECT_EQ(r.steps[3].name.rfind("ft.left", 0), 0u);
  EXPECT_EQ(r.steps[8].name.rfind("robot (HSC", 0), 0u);
  EXPECT_EQ(r.steps[9].name.rfind("real-time", 0), 0u);
  cell.robot_thread.stop();
  EXPECT_GE(cell.bridge.counters().sessions, 1u);
  EXPECT_GT(cell.bridge.counters().keepalives, 0u);
  EXPECT_EQ(cell.bridge.counters().motions, 0u);  // --check never commands motion
  EXPECT_EQ(cell.robot.q_commanded(), cell.model.q_home());
}

TEST(RunCheck, AMissingCameraRefusesNamingIt) {
  Cell cell;
  Endpoints e = cell.endpoints();
  e.camera_left = "/dev/video97";
  e.camera_right = "/dev/video98";
  std::string out;
  const int rc = run_command({"run", "--config", write_config(e), "--check"}, &out);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("ft.left (RDT " + e.ft_left + "): ok"), std::string::npos) << out;
  EXPECT_NE(out.find("ft.right (RDT " + e.ft_right + "): ok"), std::string::npos) << out;
  EXPECT_NE(out.find("cameras.left (/dev/video97): FAILED"), std::string::npos) << out;
  EXPECT_EQ(out.find("robot (HSC"), std::string::npos) << out;  // stopped there: the robot is not contacted
  cell.robot_thread.stop();
  EXPECT_EQ(cell.bridge.counters().sessions, 0u);
}

TEST(RunCheck, ARobotThatDoesNotAnswerRefusesNamingIt) {
  Cell cell;
  Endpoints e = cell.endpoints();
  // A port nothing listens on: bound, then closed.
  std::uint16_t closed = 0;
  {
    drivers::UdpSocket s(drivers::UdpEndpoint{0x7F000001U, 0});
    closed = s.local().port;
  }
  e.hsc = "127.0.0.1:" + std::to_string(closed);
  const RunConfig cfg = load_run_config(write_config(e));
  const auto t0 = std::chrono::steady_clock::now();
  const RunReport r = run_executive(cfg, test_options(true));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3.0);
  EXPECT_EQ(r.exit_code, kRunExitRefused);
  EXPECT_EQ(r.refused, "robot (HSC " + e.hsc + ")");
  ASSERT_FALSE(r.steps.empty());
  EXPECT_EQ(r.steps.back().status, "FAILED");
  EXPECT_EQ(r.steps.back().detail, "no answer within 300 ms");
  EXPECT_EQ(step_status(r, "real-time"), "");  // not reached
}

TEST(RunCheck, AStoppedFtSensorRefusesNamingIt) {
  Cell cell;
  cell.ft_running[1].store(false);  // the right sensor's server answers nothing
  const Endpoints e = cell.endpoints();
  std::string out;
  const int rc = run_command({"run", "--config", write_config(e), "--check"}, &out);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("ft.left (RDT " + e.ft_left + "): ok"), std::string::npos) << out;
  EXPECT_NE(out.find("ft.right (RDT " + e.ft_right + "): FAILED: no samples within 300 ms"), std::string::npos) << out;
  EXPECT_EQ(out.find("cameras.left"), std::string::npos) << out;  // nothing after the refusal
}

TEST(RunCheck, AFailedRealtimeStepRefusesWhenEnforced) {
  Cell cell;
  Endpoints e = cell.endpoints();
  e.realtime = "  priority: 80\n  cpu: 1023\n  enforce: true\n  lock_memory: false\n";  // no CPU 1023 here
  const RunConfig cfg = load_run_config(write_config(e));
  RunReport r = run_executive(cfg, test_options(true));
  EXPECT_EQ(r.exit_code, kRunExitRefused) << run_report_json(r);
  ASSERT_FALSE(r.steps.empty());
  EXPECT_EQ(r.steps.back().name.rfind("real-time", 0), 0u) << r.steps.back().name;
  EXPECT_NE(r.steps.back().detail.find("--no-rt-enforce to run anyway"), std::string::npos) << r.steps.back().detail;
  // --no-rt-enforce: the same failure is a warning.
  RunOptions o = test_options(true);
  o.no_rt_enforce = true;
  r = run_executive(cfg, o);
  EXPECT_EQ(r.exit_code, kRunExitOk) << run_report_json(r);
  EXPECT_EQ(step_status(r, "real-time"), "warning");
}

TEST(RunCheck, BadConfigurationExitsTwoNamingTheField) {
  Endpoints e;
  e.ft_right = "\"127.0.0.1:x\"";
  std::string out;
  EXPECT_EQ(run_command({"run", "--config", write_config(e, "bad.yaml"), "--check"}, &out), 2);
  EXPECT_NE(out.find("bad.yaml: ft.right.address: '127.0.0.1:x' is not a host:port"), std::string::npos) << out;
}

TEST(Run, CyclesUntilStoppedAndWritesTheLog) {
  Cell cell;
  const std::string cfg_path = write_config(cell.endpoints());
  const RunConfig cfg = load_run_config(cfg_path);
  RunOptions o = test_options(false);
  o.no_rt_enforce = true;
  o.log_override = temp_dir() + "/telemetry.csv";
  std::atomic<bool> stop{false};
  o.stop = &stop;
  std::thread stopper([&stop] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    stop.store(true);
  });
  const RunReport r = run_executive(cfg, o);
  stopper.join();
  EXPECT_TRUE(r.cycled) << run_report_json(r);
  EXPECT_EQ(r.stopped_by, "signal");
  EXPECT_EQ(r.exit_code, kRunExitOk) << run_report_json(r);
  EXPECT_EQ(r.final_state, "locate");  // a blank camera: still looking for the object
  EXPECT_GT(r.cycles, 100u);
  EXPECT_GT(r.telemetry_written, 50u);
  // The cycle's own wake latency, against the configured budget (the defaults here).
  EXPECT_LE(r.wake_p50_us, r.wake_p99_us);
  EXPECT_LE(r.wake_p99_us, r.wake_max_us + 1.0);  // p99 is a 1 us bin's upper edge
  EXPECT_DOUBLE_EQ(r.wake_budget_p99_us, 100.0);
  EXPECT_DOUBLE_EQ(r.wake_budget_max_us, 500.0);
  EXPECT_EQ(r.wake_within_budget, r.missed_deadlines == 0 && r.wake_p99_us <= 100.0 && r.wake_max_us <= 500.0);
  const auto j = nlohmann::json::parse(run_report_json(r));
  EXPECT_DOUBLE_EQ(j["wake_latency_us"]["max"].get<double>(), r.wake_max_us);
  EXPECT_EQ(j["wake_latency_us"]["within_budget"].get<bool>(), r.wake_within_budget);
  EXPECT_NE(run_report_text(r).find(r.wake_within_budget ? "within budget" : "OVER BUDGET"), std::string::npos)
      << run_report_text(r);
  std::ifstream log(o.log_override);
  std::string header;
  std::getline(log, header);
  EXPECT_FALSE(header.empty());
  cell.robot_thread.stop();
  EXPECT_GT(cell.bridge.counters().motions, 100u);  // the cycle drove the robot
}

}  // namespace
}  // namespace dualarm::firmware

namespace dualarm::firmware {
namespace {

TEST(DoctorConfig, TakesPriorityCpuAndInterfacesFromTheRunConfiguration) {
  const std::string dir = temp_dir();
  const std::string path = dir + "/doctor.yaml";
  write(path, R"(robot: {hsc: {address: "127.0.0.1:1", interface: lo}}
ft: {transport: can, left: {interface: vcan7}, right: {interface: vcan8}}
cameras: {left: {device: /dev/video0, calibration: l.yaml}, right: {device: /dev/video1, calibration: r.yaml}}
skeleton: {source: 10.0.0.9}
object: {name: cooler}
realtime: {priority: 71, cpu: 0, wake_budget_p99_us: 60, wake_budget_max_us: 300}
)");
  std::string out;
  (void)run_command({"doctor", "--config", path, "--jitter-s", "0", "--json"}, &out);
  EXPECT_NE(out.find("\"priority\": 71"), std::string::npos) << out;
  EXPECT_NE(out.find("\"vcan7\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"vcan8\""), std::string::npos) << out;  // one bus per wrist: both checked
  EXPECT_NE(out.find("\"config\": \"" + path + "\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"robot_iface\": \"lo\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"budget_p99_us\": 60"), std::string::npos) << out;
  EXPECT_NE(out.find("\"budget_max_us\": 300"), std::string::npos) << out;
  // The command line wins.
  (void)run_command(
      {"doctor", "--config", path, "--priority", "60", "--budget-max-us", "400", "--jitter-s", "0", "--json"}, &out);
  EXPECT_NE(out.find("\"priority\": 60"), std::string::npos) << out;
  EXPECT_NE(out.find("\"budget_max_us\": 400"), std::string::npos) << out;
  EXPECT_NE(out.find("\"budget_p99_us\": 60"), std::string::npos) << out;
  // A bad file: exit 2, naming it.
  EXPECT_EQ(run_command({"doctor", "--config", dir + "/none.yaml"}, &out), 2);
  EXPECT_NE(out.find("none.yaml: cannot be read"), std::string::npos) << out;
}

}  // namespace
}  // namespace dualarm::firmware
