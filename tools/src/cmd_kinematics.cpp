// `dualarm kinematics`: both tools' (or flanges') poses and the 12x15 Jacobian at a configuration.
#include "commands.hpp"
#include "options.hpp"

#include <dualarm/control/kinematics.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

namespace dualarm::tools {
namespace {

struct KinematicsArgs {
  std::string q;
  std::string robot;
  std::string tool = "pad";
  bool json = false;
};

int run_kinematics(const KinematicsArgs& args) {
  const control::DualArmModel model(load_robot(args.robot));
  const auto values = parse_csv_numbers(args.q, control::kNumJoints, "--q");
  control::Vector15d q;
  for (int i = 0; i < control::kNumJoints; ++i) q[i] = values[static_cast<std::size_t>(i)];
  const bool flange = args.tool == "none";
  control::KinematicsData kin;
  control::forward_kinematics(model, q, kin, flange ? control::JacobianPoint::kFlange : control::JacobianPoint::kTool);

  nlohmann::json j;
  j["robot"] = model.name();
  j["frame"] = flange ? "flange" : "tool";
  j["q_rad"] = values;
  for (control::Arm arm : control::kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    const control::Transform& X = flange ? kin.X_BF[a] : kin.X_BT[a];
    Eigen::Quaterniond quat(X.R);
    if (quat.w() < 0) quat.coeffs() = -quat.coeffs();
    j[control::arm_name(arm)] = {{"position", {X.p.x(), X.p.y(), X.p.z()}},
                                 {"quaternion", {quat.w(), quat.x(), quat.y(), quat.z()}}};
  }
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < control::kTaskDim; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < control::kNumJoints; ++c) row.push_back(kin.J(r, c));
    rows.push_back(row);
  }
  j["jacobian"] = rows;
  j["jacobian_rows"] = {"wx_l", "wy_l", "wz_l", "vx_l", "vy_l", "vz_l", "wx_r", "wy_r", "wz_r", "vx_r", "vy_r", "vz_r"};
  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("robot %s, %s frames in the base frame\n", model.name().c_str(), flange ? "flange" : "tool");
  for (control::Arm arm : control::kArms) {
    const auto& p = j[control::arm_name(arm)]["position"];
    const auto& qq = j[control::arm_name(arm)]["quaternion"];
    std::printf("%-5s position [m] % .6f % .6f % .6f   quaternion (w,x,y,z) % .6f % .6f % .6f % .6f\n",
                control::arm_name(arm), p[0].get<double>(), p[1].get<double>(), p[2].get<double>(), qq[0].get<double>(),
                qq[1].get<double>(), qq[2].get<double>(), qq[3].get<double>());
  }
  std::printf("jacobian (rows omega_L, v_L, omega_R, v_R; v at the %s point):\n", flange ? "flange" : "tool");
  for (int r = 0; r < control::kTaskDim; ++r) {
    for (int c = 0; c < control::kNumJoints; ++c) std::printf("% .4f ", kin.J(r, c));
    std::printf("\n");
  }
  return 0;
}

}  // namespace

void add_kinematics_command(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<KinematicsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "kinematics", "Forward kinematics of both tools and the 12x15 Jacobian (eq. 1) at a configuration");
  cmd->add_option("--q", args->q,
                  "15 joint angles [rad], comma-separated: torso, left S L E U R B T, right S L E U R B T")
      ->required();
  cmd->add_option("--robot", args->robot, "robot model YAML file (default: the built-in Motoman SDA10)");
  cmd->add_option("--tool", args->tool, "'pad' for the contact pads (default), 'none' for the flanges")
      ->check(CLI::IsMember({"pad", "none"}));
  cmd->add_flag("--json", args->json, "print JSON: left/right {position [m], quaternion [w,x,y,z]}, jacobian");
  cmd->callback([args, &ctx] { ctx.exit_code = run_kinematics(*args); });
}

}  // namespace dualarm::tools
