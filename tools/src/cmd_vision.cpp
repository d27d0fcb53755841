// `dualarm vision`: AprilTag detections in one image; with a calibration and a tag layout also each
// tag's two planar pose solutions, the voted plane pose and which tags voted (docs/vision.md).
#include "commands.hpp"
#include "vision_sweep.hpp"

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/vision/calibration.hpp>
#include <dualarm/vision/detector.hpp>
#include <dualarm/vision/image_io.hpp>
#include <dualarm/vision/plane_pose.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace dualarm::tools {
namespace {

struct VisionArgs {
  std::string image;
  std::string camera;
  std::string tags;
  std::string family;
  float decimate = 2.0F;
  float min_margin = 30.0F;
  bool json = false;
};

nlohmann::json pose_json(const control::Transform& X) {
  Eigen::Quaterniond q(X.R);
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return {{"position_m", {X.p.x(), X.p.y(), X.p.z()}}, {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

int run_vision(const VisionArgs& args) {
  const control::GrayFrame image = vision::load_gray_image(args.image);
  std::optional<control::TagLayout> layout;
  std::optional<control::CameraIntrinsics> K;
  if (!args.tags.empty()) layout = config::load_tag_layout_file(args.tags);
  if (!args.camera.empty()) {
    K = vision::load_calibration_file(args.camera);
    if (K->width_px != image.width || K->height_px != image.height)
      throw std::runtime_error(args.camera + ": calibrated for " + std::to_string(K->width_px) + "x" +
                               std::to_string(K->height_px) + " but " + args.image + " is " +
                               std::to_string(image.width) + "x" + std::to_string(image.height));
  }
  vision::DetectorParams dp;
  dp.quad_decimate = args.decimate;
  dp.family = !args.family.empty() ? args.family : layout ? layout->family : std::string("tag36h11");
  vision::TagDetector detector(dp);
  vision::RejectionParams rp;
  rp.min_decision_margin = args.min_margin;
  std::vector<vision::TagDetection> dets;
  detector.detect(vision::ImageView(image), rp, dets);

  nlohmann::json j;
  j["image"] = args.image;
  j["width"] = image.width;
  j["height"] = image.height;
  j["family"] = dp.family;
  j["pixel_convention"] = "pixel centres at integer coordinates (OpenCV); libapriltag's are +0.5";
  j["corner_order"] = "bottom-left, bottom-right, top-right, top-left of the upright tag";
  nlohmann::json jd = nlohmann::json::array();
  for (const auto& d : dets) {
    nlohmann::json c = nlohmann::json::array();
    for (const auto& p : d.corners_px) c.push_back({p.x(), p.y()});
    jd.push_back({{"id", d.id},
                  {"hamming", d.hamming},
                  {"decision_margin", d.decision_margin},
                  {"corners_px", c},
                  {"center_px", {d.center_px.x(), d.center_px.y()}},
                  {"accepted", d.accepted()},
                  {"reject", vision::to_string(d.reject)}});
  }
  j["detections"] = jd;

  if (layout && K) {
    nlohmann::json jp = nlohmann::json::array();
    for (std::size_t pi = 0; pi < layout->planes.size(); ++pi) {
      const control::TagPlane& plane = layout->planes[pi];
      const vision::PlaneEstimate est = vision::estimate_plane(plane, static_cast<int>(pi), dets, *K);
      nlohmann::json p;
      p["plane"] = plane.name;
      p["valid"] = est.valid;
      p["accepted_tags"] = est.num_accepted;
      nlohmann::json tags = nlohmann::json::array();
      nlohmann::json voters = nlohmann::json::array();
      for (std::size_t k = 0; k < est.num_tags; ++k) {
        const vision::PlaneTagVote& v = est.tags[k];
        nlohmann::json sols = nlohmann::json::array();
        for (int s = 0; s < v.pose.num_solutions; ++s) {
          nlohmann::json js = pose_json(v.pose.X_CG[static_cast<std::size_t>(s)]);
          js["reprojection_rms_px"] = v.pose.reprojection_rms_px[static_cast<std::size_t>(s)];
          sols.push_back(js);
        }
        tags.push_back({{"id", v.id},
                        {"role", v.layout_index == 0 ? "target" : "support"},
                        {"solutions_X_CG", sols},
                        {"voted", v.voted},
                        {"chosen_solution", v.chosen},
                        {"best_solution_angle_to_plane_deg", v.best_solution_angle_rad * 180.0 / M_PI}});
        if (v.voted) voters.push_back(v.id);
      }
      p["tags"] = tags;
      p["voters"] = voters;
      if (est.valid) {
        p["X_CP_voted"] = pose_json(est.X_CP_voted);
        p["X_CP"] = pose_json(est.X_CP);
        p["X_CG_target"] = pose_json(est.X_CG_target);
        p["refined"] = est.refined;
        p["rms_px"] = est.rms_px;
        p["confidence"] = est.confidence;
      }
      jp.push_back(p);
    }
    j["planes"] = jp;
  }

  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s: %dx%d, family %s, %zu detections (corners in px, pixel centres at integers)\n", args.image.c_str(),
              image.width, image.height, dp.family.c_str(), dets.size());
  for (const auto& d : dets) {
    std::printf("  id %4d  margin %6.1f  hamming %d  %-11s", d.id, static_cast<double>(d.decision_margin), d.hamming,
                d.accepted() ? "accepted" : vision::to_string(d.reject));
    for (const auto& p : d.corners_px) std::printf(" (%.2f, %.2f)", p.x(), p.y());
    std::printf("\n");
  }
  if (j.contains("planes")) {
    for (const auto& p : j["planes"]) {
      std::printf("plane %s: %s, %d accepted tags, voters %s\n", p["plane"].get<std::string>().c_str(),
                  p["valid"].get<bool>() ? "valid" : "not seen", p["accepted_tags"].get<int>(),
                  p["voters"].dump().c_str());
      for (const auto& t : p["tags"]) {
        std::printf("  tag %d (%s)%s\n", t["id"].get<int>(), t["role"].get<std::string>().c_str(),
                    t["voted"].get<bool>() ? " voted" : "");
        int s = 0;
        for (const auto& sol : t["solutions_X_CG"]) {
          std::printf("    solution %d: p [m] % .4f % .4f % .4f  q % .4f % .4f % .4f % .4f  rms %.3f px\n", s++,
                      sol["position_m"][0].get<double>(), sol["position_m"][1].get<double>(),
                      sol["position_m"][2].get<double>(), sol["quaternion_wxyz"][0].get<double>(),
                      sol["quaternion_wxyz"][1].get<double>(), sol["quaternion_wxyz"][2].get<double>(),
                      sol["quaternion_wxyz"][3].get<double>(), sol["reprojection_rms_px"].get<double>());
        }
      }
      if (p["valid"].get<bool>()) {
        const auto& X = p["X_CP"];
        std::printf(
            "  plane pose X_CP: p [m] % .4f % .4f % .4f  q % .4f % .4f % .4f % .4f  (%s, rms %.3f px, confidence "
            "%.2f)\n",
            X["position_m"][0].get<double>(), X["position_m"][1].get<double>(), X["position_m"][2].get<double>(),
            X["quaternion_wxyz"][0].get<double>(), X["quaternion_wxyz"][1].get<double>(),
            X["quaternion_wxyz"][2].get<double>(), X["quaternion_wxyz"][3].get<double>(),
            p["refined"].get<bool>() ? "refined" : "voted", p["rms_px"].get<double>(), p["confidence"].get<double>());
      }
    }
  }
  return 0;
}

}  // namespace

void add_vision_command(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<VisionArgs>();
  CLI::App* cmd = app.add_subcommand("vision",
                                     "AprilTag detections in an image; with --camera and --tags also each tag's two "
                                     "pose solutions and the voted plane pose");
  auto sweep = std::make_shared<VisionSweepArgs>();
  auto sweep_on = std::make_shared<bool>(false);
  auto* image = cmd->add_option("--image", args->image, "image file (PNG, JPEG, PGM, ...), read as 8-bit grayscale");
  auto* sw = cmd->add_flag(
      "--sweep", *sweep_on,
      "instead of an image: the synthetic accuracy sweep of docs/vision.md (distance, tilt, noise)");
  image->excludes(sw);
  cmd->add_option("--trials", sweep->trials, "--sweep: random views per row (default 8)")->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", sweep->seed, "--sweep: seed of the views and the noise (default 1)");
  auto* cam = cmd->add_option("--camera", args->camera,
                              "calibration: OpenCV FileStorage YAML or ROS camera_info YAML (needs --tags)");
  auto* tags = cmd->add_option("--tags", args->tags,
                               "tag-layout file, e.g. config/tags/cardboard_box.yaml (needs --camera)");
  cam->needs(tags);
  tags->needs(cam);
  cmd->add_option("--decimate", args->decimate, "quad search on a 1/D image (1 = full resolution; default 2)")
      ->check(CLI::Range(1.0F, 8.0F));
  cmd->add_option("--family", args->family, "tag family (default: the layout's, else tag36h11)");
  cmd->add_option("--min-margin", args->min_margin, "reject detections with a smaller decision margin (default 30)");
  cmd->add_flag("--json", args->json, "print JSON");
  cmd->callback([args, sweep, sweep_on, &ctx] {
    if (*sweep_on) {
      sweep->decimate = args->decimate;
      sweep->json = args->json;
      ctx.exit_code = run_vision_sweep(*sweep);
      return;
    }
    if (args->image.empty()) throw CLI::RequiredError("--image (or --sweep)");
    ctx.exit_code = run_vision(*args);
  });
}

}  // namespace dualarm::tools
