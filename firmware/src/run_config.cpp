#include <dualarm/firmware/run_config.hpp>

#include <dualarm/config/robot_config.hpp>
#include <dualarm/config/yaml_fields.hpp>
#include <dualarm/drivers/udp.hpp>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace dualarm::firmware {
namespace {

// The YAML field reader of every dualarm file format (config/yaml_fields.hpp); the run
// configuration reads settings: absent or null gives the default.
using config::yaml::Parser;

// "host:port" (port required) or "host[:port]"; checked by the driver's own parser.
std::string endpoint(const Parser& p, const YAML::Node& n, const std::string& field, bool port_required,
                     std::uint16_t def_port) {
  const std::string s = p.text_setting(n, field, true);
  const auto colon = s.rfind(':');
  if (port_required && (colon == std::string::npos || colon + 1 == s.size()))
    p.fail(field, "'" + s + "' is not a host:port");
  try {
    (void)drivers::parse_udp_endpoint(s, def_port, field);
  } catch (const std::exception&) {
    p.fail(field, "'" + s + "' is not a host:port");
  }
  return s;
}

control::Matrix3d rpy_deg_to_R(const control::Vector3d& rpy_deg) {
  const double k = std::numbers::pi / 180.0;
  return (Eigen::AngleAxisd(rpy_deg.z() * k, control::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy_deg.y() * k, control::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy_deg.x() * k, control::Vector3d::UnitX()))
      .toRotationMatrix();
}

void parse_teleop(const Parser& p, const YAML::Node& n, vision::TeleopParams& t) {
  p.expect_optional_map(n, "teleop",
                        {"R_BK", "rpy_BK_deg", "scale", "max_speed_m_s", "max_rate_rad_s", "max_rotation_rad",
                         "box_min_m", "box_max_m", "width_gate_m"});
  if (!Parser::present(n)) return;
  if (Parser::present(n["R_BK"]) && Parser::present(n["rpy_BK_deg"]))
    p.fail("teleop.R_BK", "give R_BK or rpy_BK_deg, not both");
  if (Parser::present(n["R_BK"])) {
    const YAML::Node m = n["R_BK"];
    if (!m.IsSequence() || m.size() != 3) p.fail("teleop.R_BK", "expected a 3x3 matrix (three rows of three numbers)");
    control::Matrix3d R;
    for (std::size_t r = 0; r < 3; ++r) {
      const std::string f = "teleop.R_BK[" + std::to_string(r) + "]";
      if (!m[r].IsSequence() || m[r].size() != 3) p.fail(f, "expected a row of three numbers");
      for (std::size_t c = 0; c < 3; ++c)
        R(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = p.number_setting(
            m[r][c], f + "[" + std::to_string(c) + "]", 0.0);
    }
    if ((R * R.transpose() - control::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0.0)
      p.fail("teleop.R_BK", "not a rotation (R R^T = I, det R = +1, to 1e-6)");
    t.R_BK = R;
  }
  if (Parser::present(n["rpy_BK_deg"]))
    t.R_BK = rpy_deg_to_R(p.vector3_setting(n["rpy_BK_deg"], "teleop.rpy_BK_deg", {}));
  t.scale = p.number_setting(n["scale"], "teleop.scale", t.scale, true);
  t.max_speed_m_s = p.number_setting(n["max_speed_m_s"], "teleop.max_speed_m_s", t.max_speed_m_s, true);
  t.max_rate_rad_s = p.number_setting(n["max_rate_rad_s"], "teleop.max_rate_rad_s", t.max_rate_rad_s, true);
  t.max_rotation_rad = p.number_setting(n["max_rotation_rad"], "teleop.max_rotation_rad", t.max_rotation_rad, true);
  t.box_min_m = p.vector3_setting(n["box_min_m"], "teleop.box_min_m", t.box_min_m);
  t.box_max_m = p.vector3_setting(n["box_max_m"], "teleop.box_max_m", t.box_max_m);
  if ((t.box_min_m.array() >= t.box_max_m.array()).any())
    p.fail("teleop.box_max_m", "must be above box_min_m in every axis");
  t.width_gate_m = p.number_setting(n["width_gate_m"], "teleop.width_gate_m", t.width_gate_m, true);
}

}  // namespace

RunConfig parse_run_config(const std::string& text, const std::string& file_name, const std::string& base_dir) {
  const Parser p(file_name, base_dir);
  YAML::Node root = p.load(text);  // not const: root["absent"] must stay a usable (undefined) node
  if (!root.IsMap()) p.fail("", "expected a mapping of sections (robot, ft, cameras, ...)");
  p.expect_optional_map(
      root, "", {"robot", "ft", "cameras", "skeleton", "object", "grasp", "realtime", "log", "supervisor", "teleop"});
  for (const char* required : {"robot", "ft", "cameras", "skeleton", "object"})
    if (!Parser::present(root[required])) p.fail(required, "required section");

  RunConfig c;
  c.path = file_name;

  // robot
  const YAML::Node robot = root["robot"];
  p.expect_optional_map(robot, "robot", {"model", "hsc"});
  {
    const std::string m = p.text_setting(robot["model"], "robot.model", false, "builtin");
    c.robot_model = m == "builtin" ? "" : p.path_setting(robot["model"], "robot.model", true);
    const YAML::Node h = robot["hsc"];
    if (!Parser::present(h)) p.fail("robot.hsc", "required");
    p.expect_optional_map(h, "robot.hsc", {"address", "local_port", "link_timeout_ms", "loss_cycles", "interface"});
    c.hsc.address = endpoint(p, h["address"], "robot.hsc.address", true, 0);
    c.hsc.local_port = static_cast<std::uint16_t>(
        p.integer_setting(h["local_port"], "robot.hsc.local_port", 0, 65535, 0));
    c.hsc.link_timeout_ms = static_cast<int>(
        p.integer_setting(h["link_timeout_ms"], "robot.hsc.link_timeout_ms", 1, 60000, 2000));
    c.hsc.interface_name = p.text_setting(h["interface"], "robot.hsc.interface", false);
    c.hsc.loss_cycles = static_cast<std::uint32_t>(
        p.integer_setting(h["loss_cycles"], "robot.hsc.loss_cycles", 2, 1000, 20));
  }

  // ft
  const YAML::Node ft = root["ft"];
  p.expect_optional_map(ft, "ft",
                        {"transport", "left", "right", "counts_per_force", "counts_per_torque", "timeout_ms"});
  c.ft.transport = p.text_setting(ft["transport"], "ft.transport", false, "rdt");
  if (c.ft.transport != "rdt" && c.ft.transport != "can")
    p.fail("ft.transport", "'" + c.ft.transport + "': rdt or can");
  c.ft.counts_per_force = p.number_setting(ft["counts_per_force"], "ft.counts_per_force", c.ft.counts_per_force, true);
  c.ft.counts_per_torque = p.number_setting(ft["counts_per_torque"], "ft.counts_per_torque", c.ft.counts_per_torque,
                                            true);
  c.ft.timeout_ms = static_cast<int>(p.integer_setting(ft["timeout_ms"], "ft.timeout_ms", 1, 60000, 1000));
  for (std::size_t a = 0; a < 2; ++a) {
    const std::string side = a == 0 ? "left" : "right";
    const std::string f = "ft." + side;
    const YAML::Node s = ft[side];
    if (!Parser::present(s)) p.fail(f, "required");
    RunFtSensorConfig& sc = c.ft.sensors[a];
    if (c.ft.transport == "rdt") {
      p.expect_optional_map(s, f, {"address", "mount_z_m", "mount_yaw_deg", "tool_mass_kg", "tool_com_m"});
      sc.address = endpoint(p, s["address"], f + ".address", false, 49152);
    } else {
      p.expect_optional_map(s, f, {"interface", "base_id", "mount_z_m", "mount_yaw_deg", "tool_mass_kg", "tool_com_m"});
      sc.interface_name = p.text_setting(s["interface"], f + ".interface", true);
      sc.base_id = static_cast<std::uint8_t>(p.integer_setting(s["base_id"], f + ".base_id", 0, 0x7F, 0x20));
    }
    sc.mount_z_m = p.number_setting(s["mount_z_m"], f + ".mount_z_m", sc.mount_z_m);
    if (sc.mount_z_m < 0.0 || sc.mount_z_m > 0.3) p.fail(f + ".mount_z_m", "out of range [0, 0.3] m");
    sc.mount_yaw_deg = p.number_setting(s["mount_yaw_deg"], f + ".mount_yaw_deg", sc.mount_yaw_deg);
    if (std::abs(sc.mount_yaw_deg) > 360.0) p.fail(f + ".mount_yaw_deg", "out of range [-360, 360] deg");
    sc.tool_mass_kg = p.number_setting(s["tool_mass_kg"], f + ".tool_mass_kg", sc.tool_mass_kg);
    if (sc.tool_mass_kg < 0.0 || sc.tool_mass_kg > 10.0) p.fail(f + ".tool_mass_kg", "out of range [0, 10] kg");
    sc.p_SCm_S = p.vector3_setting(s["tool_com_m"], f + ".tool_com_m", sc.p_SCm_S);
    if (sc.p_SCm_S.norm() > 0.5) p.fail(f + ".tool_com_m", "more than 0.5 m from the sensor");
  }

  // cameras
  const YAML::Node cams = root["cameras"];
  p.expect_optional_map(cams, "cameras", {"left", "right"});
  for (std::size_t a = 0; a < 2; ++a) {
    const std::string side = a == 0 ? "left" : "right";
    const std::string f = "cameras." + side;
    const YAML::Node s = cams[side];
    if (!Parser::present(s)) p.fail(f, "required");
    p.expect_optional_map(s, f, {"device", "calibration", "width", "height", "fps"});
    RunCameraConfig& cc = c.cameras[a];
    cc.device = p.text_setting(s["device"], f + ".device", true);
    cc.calibration = p.path_setting(s["calibration"], f + ".calibration", true);
    cc.width = static_cast<int>(p.integer_setting(s["width"], f + ".width", 16, 8192, 640));
    cc.height = static_cast<int>(p.integer_setting(s["height"], f + ".height", 16, 8192, 480));
    cc.fps = p.number_setting(s["fps"], f + ".fps", 30.0, true);
  }

  // skeleton
  const YAML::Node sk = root["skeleton"];
  p.expect_optional_map(sk, "skeleton", {"port", "bind", "source", "stale_ms", "timeout_ms"});
  c.skeleton.port = static_cast<std::uint16_t>(p.integer_setting(sk["port"], "skeleton.port", 0, 65535, 50300));
  c.skeleton.bind = p.text_setting(sk["bind"], "skeleton.bind", false, "0.0.0.0");
  try {
    (void)drivers::parse_udp_endpoint(c.skeleton.bind, 0, "skeleton.bind");
  } catch (const std::exception&) {
    p.fail("skeleton.bind", "'" + c.skeleton.bind + "' is not an IPv4 address or host name");
  }
  c.skeleton.source = endpoint(p, sk["source"], "skeleton.source", false, 0);
  c.skeleton.stale_ms = static_cast<int>(p.integer_setting(sk["stale_ms"], "skeleton.stale_ms", 1, 10000, 150));
  c.skeleton.timeout_ms = static_cast<int>(p.integer_setting(sk["timeout_ms"], "skeleton.timeout_ms", 1, 60000, 500));

  // object
  const YAML::Node ob = root["object"];
  p.expect_optional_map(ob, "object", {"name", "file", "tags"});
  c.object.name = p.text_setting(ob["name"], "object.name", false);
  c.object.file = p.path_setting(ob["file"], "object.file", false);
  c.object.tags = p.path_setting(ob["tags"], "object.tags", false);
  if (c.object.name.empty() == c.object.file.empty())
    p.fail("object", "give exactly one of name (a built-in object) or file");
  if (!c.object.file.empty() && c.object.tags.empty())
    p.fail("object.tags", "required with object.file (its tag layout)");

  // grasp: the cell's gravity and the squeeze-gain rule (config/grasp_settings.hpp)
  const YAML::Node gr = root["grasp"];
  p.expect_optional_map(
      gr, "grasp",
      {"squeeze_setpoint_n", "squeeze_gain_m_s_n", "gravity_m_s2", "squeeze_loop_gain_1_s", "auto_squeeze_gain"});
  c.squeeze_setpoint_n = p.number_setting(gr["squeeze_setpoint_n"], "grasp.squeeze_setpoint_n", c.squeeze_setpoint_n,
                                          true);
  c.squeeze_gain_m_s_n = p.number_setting(gr["squeeze_gain_m_s_n"], "grasp.squeeze_gain_m_s_n", c.squeeze_gain_m_s_n,
                                          true);
  c.grasp.g_B = p.vector3_setting(gr["gravity_m_s2"], "grasp.gravity_m_s2", c.grasp.g_B);
  if (!(c.grasp.g_B.norm() > 1.0)) p.fail("grasp.gravity_m_s2", "must be gravity in the base frame (|g| > 1 m/s^2)");
  c.grasp.squeeze_loop_gain_1_s = p.number_setting(gr["squeeze_loop_gain_1_s"], "grasp.squeeze_loop_gain_1_s",
                                                   c.grasp.squeeze_loop_gain_1_s, true);
  c.grasp.auto_squeeze_gain = p.bool_setting(gr["auto_squeeze_gain"], "grasp.auto_squeeze_gain",
                                             c.grasp.auto_squeeze_gain);

  // realtime
  const YAML::Node rt = root["realtime"];
  p.expect_optional_map(rt, "realtime",
                        {"priority", "cpu", "enforce", "lock_memory", "wake_budget_p99_us", "wake_budget_max_us"});
  c.realtime.priority = static_cast<int>(p.integer_setting(rt["priority"], "realtime.priority", 1, 99, 80));
  c.realtime.cpu = static_cast<int>(p.integer_setting(rt["cpu"], "realtime.cpu", -1, 1023, -1));
  c.realtime.enforce = p.bool_setting(rt["enforce"], "realtime.enforce", true);
  c.realtime.lock_memory = p.bool_setting(rt["lock_memory"], "realtime.lock_memory", true);
  c.realtime.wake_budget_p99_us = p.number_setting(rt["wake_budget_p99_us"], "realtime.wake_budget_p99_us", 100.0,
                                                   true);
  c.realtime.wake_budget_max_us = p.number_setting(rt["wake_budget_max_us"], "realtime.wake_budget_max_us", 500.0,
                                                   true);
  for (const auto& [v, f] : {std::pair{c.realtime.wake_budget_p99_us, "realtime.wake_budget_p99_us"},
                             std::pair{c.realtime.wake_budget_max_us, "realtime.wake_budget_max_us"}})
    if (v >= 2000.0) p.fail(f, "must be below the 2000 us cycle period (a wake that late is a missed deadline)");
  if (c.realtime.wake_budget_max_us < c.realtime.wake_budget_p99_us)
    p.fail("realtime.wake_budget_max_us", "below realtime.wake_budget_p99_us");

  // log
  const YAML::Node lg = root["log"];
  p.expect_optional_map(lg, "log", {"csv", "flush_on_fault"});
  c.log.csv = p.path_setting(lg["csv"], "log.csv", false);
  c.log.flush_on_fault = p.bool_setting(lg["flush_on_fault"], "log.flush_on_fault", true);

  // supervisor
  const YAML::Node su = root["supervisor"];
  p.expect_optional_map(su, "supervisor",
                        {"locate_timeout_s", "approach_timeout_s", "motion_timeout_s", "ease_fraction"});
  c.supervisor.locate_timeout_s = p.number_setting(su["locate_timeout_s"], "supervisor.locate_timeout_s",
                                                   c.supervisor.locate_timeout_s, true);
  c.supervisor.approach_timeout_s = p.number_setting(su["approach_timeout_s"], "supervisor.approach_timeout_s",
                                                     c.supervisor.approach_timeout_s, true);
  c.supervisor.motion_timeout_s = p.number_setting(su["motion_timeout_s"], "supervisor.motion_timeout_s",
                                                   c.supervisor.motion_timeout_s, true);
  c.supervisor.ease_fraction = p.number_setting(su["ease_fraction"], "supervisor.ease_fraction",
                                                c.supervisor.ease_fraction, true);
  if (c.supervisor.ease_fraction > 1.0) p.fail("supervisor.ease_fraction", "must be in (0, 1]");

  parse_teleop(p, root["teleop"], c.teleop);
  return c;
}

RunConfig load_run_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw config::ConfigLoadError(path, "", "cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  return parse_run_config(ss.str(), path, dir.string());
}

}  // namespace dualarm::firmware
