// The synthetic sweep: the simulated wrist camera looks at an object's left tag plane from
// seeded random views; the pipeline's voted plane pose is compared with the truth.
#include "vision_sweep.hpp"

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/hostsim/simulated_camera.hpp>
#include <dualarm/vision/detector.hpp>
#include <dualarm/vision/plane_pose.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace dualarm::tools {
namespace {

constexpr double kDeg = M_PI / 180.0;

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(
      std::min<double>(static_cast<double>(v.size() - 1), std::floor(q * static_cast<double>(v.size() - 1) + 0.5)));
  return v[i];
}

struct Cell {
  double distance_m = 0.0;
  double tilt_deg = 0.0;
  double noise = 0.0;
  int views = 0;
  int found = 0;        // plane estimate valid
  int plane_flips = 0;  // voted normal > 5 deg from the truth
  int views_3plus = 0;  // target + >= 3 supports accepted
  int flips_3plus = 0;
  int tag_solutions = 0;
  int tag_flips = 0;  // a tag's best solution is the mirrored one (against the voted plane)
  std::vector<double> pos_mm;
  std::vector<double> rot_deg;
};

}  // namespace

int run_vision_sweep(const VisionSweepArgs& args) {
  const control::TagLayout layout = config::built_in_tag_layout(args.object);
  const control::CameraIntrinsics K = control::default_wrist_camera();
  const control::TagPlane& plane = layout.planes[0];
  vision::DetectorParams dp;
  dp.quad_decimate = args.decimate;
  vision::TagDetector detector(dp);
  std::vector<vision::TagDetection> dets;
  control::GrayFrame frame;
  frame.allocate(K.width_px, K.height_px);

  const std::vector<double> distances{0.3, 0.4, 0.5, 0.6, 0.8, 1.0};
  const std::vector<double> tilts{0.0, 15.0, 30.0, 45.0, 60.0};
  const std::vector<double> noises{0.0, 2.0, 5.0};
  std::vector<Cell> cells;
  std::mt19937 rng(args.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::uint32_t seq = 1;
  for (double noise : noises) {
    hostsim::CameraEffects fx;
    fx.supersample = 3;
    fx.blur_sigma_px = 0.6;
    fx.noise_sigma = noise;
    hostsim::SimulatedCamera camera(K, layout, fx, args.seed);
    for (double d : distances) {
      for (double tilt : tilts) {
        Cell c;
        c.distance_m = d;
        c.tilt_deg = tilt;
        c.noise = noise;
        for (int t = 0; t < args.trials; ++t) {
          // Facing the camera, upright up to a random roll, tilted about a random in-plane axis,
          // the plane centre off the axis by up to 10 % of the distance.
          control::Matrix3d R0;
          R0 << 1, 0, 0, 0, -1, 0, 0, 0, -1;
          const double roll = 30.0 * kDeg * uni(rng);
          const double axis_angle = M_PI * uni(rng);
          const control::Vector3d axis(std::cos(axis_angle), std::sin(axis_angle), 0.0);
          control::Transform X_CP;
          X_CP.R = Eigen::AngleAxisd(roll, control::Vector3d::UnitZ()).toRotationMatrix() * R0 *
                   Eigen::AngleAxisd(tilt * kDeg, axis).toRotationMatrix();
          X_CP.p = control::Vector3d(0.1 * d * uni(rng), 0.1 * d * uni(rng), d);
          const control::Transform X_CO = X_CP * plane.X_OP.inverse();
          (void)camera.render(X_CO, seq++, frame);
          detector.detect(vision::ImageView(frame), vision::RejectionParams{}, dets);
          const vision::PlaneEstimate est = vision::estimate_plane(plane, 0, dets, K);
          ++c.views;
          if (!est.valid) continue;
          ++c.found;
          // A flip: the normal is more than 5 deg off and nearer the truth's mirror image about
          // the line of sight (the other planar solution) than the truth.
          const control::Vector3d l = -X_CP.p.normalized();
          const control::Vector3d n_true = X_CP.R.col(2);
          const control::Vector3d n_mirror = 2.0 * n_true.dot(l) * l - n_true;
          const control::Vector3d n_est = est.X_CP.R.col(2);
          const bool flipped = vision::normal_angle_rad(est.X_CP.R, X_CP.R) > 5.0 * kDeg &&
                               n_est.dot(n_mirror) > n_est.dot(n_true);
          c.plane_flips += flipped ? 1 : 0;
          if (est.num_accepted >= 4) {
            ++c.views_3plus;
            c.flips_3plus += flipped ? 1 : 0;
          }
          c.pos_mm.push_back(1e3 * (est.X_CP.p - X_CP.p).norm());
          c.rot_deg.push_back(vision::rotation_angle_rad(est.X_CP.R, X_CP.R) / kDeg);
          for (std::size_t k = 0; k < est.num_tags; ++k) {
            const auto& v = est.tags[k];
            if (v.pose.num_solutions < 2) continue;
            ++c.tag_solutions;
            const control::Matrix3d R_PG = plane.tag(static_cast<std::size_t>(v.layout_index)).X_PG().R;
            const double a0 = vision::normal_angle_rad(v.pose.X_CG[0].R * R_PG.transpose(), est.X_CP.R);
            const double a1 = vision::normal_angle_rad(v.pose.X_CG[1].R * R_PG.transpose(), est.X_CP.R);
            if (a1 < a0) ++c.tag_flips;
          }
        }
        cells.push_back(std::move(c));
      }
    }
  }

  if (args.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& c : cells)
      j.push_back(
          {{"distance_m", c.distance_m},
           {"tilt_deg", c.tilt_deg},
           {"noise_sigma", c.noise},
           {"views", c.views},
           {"found", c.found},
           {"position_error_mm_median", percentile(c.pos_mm, 0.5)},
           {"position_error_mm_max", percentile(c.pos_mm, 1.0)},
           {"rotation_error_deg_median", percentile(c.rot_deg, 0.5)},
           {"rotation_error_deg_max", percentile(c.rot_deg, 1.0)},
           {"plane_flips", c.plane_flips},
           {"views_with_3plus_supports", c.views_3plus},
           {"plane_flips_with_3plus_supports", c.flips_3plus},
           {"single_tag_flip_rate", c.tag_solutions > 0 ? static_cast<double>(c.tag_flips) / c.tag_solutions : 0.0}});
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf(
      "object %s (left plane: target %.0f mm, %zu supports %.0f mm), 640x480, f = %.0f px, "
      "blur 0.6 px, %d views per row, decimate %g, seed %u\n\n",
      args.object.c_str(), 1e3 * plane.target.size_m, plane.support.size(),
      plane.support.empty() ? 0.0 : 1e3 * plane.support[0].size_m, K.fx_px, args.trials,
      static_cast<double>(args.decimate), args.seed);
  std::printf(
      "| noise [grey] | distance [m] | tilt [deg] | found | pos. err. median / max [mm] | rot. err. median / max [deg] "
      "| "
      "voted flips (>= 3 supports) | single-tag flip rate |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& c : cells) {
    std::printf("| %.0f | %.1f | %.0f | %d/%d | %.2f / %.2f | %.2f / %.2f | %d (%d of %d) | %.0f %% |\n", c.noise,
                c.distance_m, c.tilt_deg, c.found, c.views, percentile(c.pos_mm, 0.5), percentile(c.pos_mm, 1.0),
                percentile(c.rot_deg, 0.5), percentile(c.rot_deg, 1.0), c.plane_flips, c.flips_3plus, c.views_3plus,
                c.tag_solutions > 0 ? 100.0 * c.tag_flips / c.tag_solutions : 0.0);
  }
  return 0;
}

}  // namespace dualarm::tools
