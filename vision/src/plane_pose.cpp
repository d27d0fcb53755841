// Per-tag IPPE poses, the plane vote and the joint refinement (plane_pose.hpp has the method).
#include <dualarm/vision/plane_pose.hpp>

#include "cv_convert.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace dualarm::vision {
namespace {

using control::Transform;

// Normal of a pose's plane (its z axis) in C.
control::Vector3d normal_of(const Transform& X) { return X.R.col(2); }

double corner_rms_px(const std::vector<cv::Point3d>& obj, const std::vector<cv::Point2d>& img, const Transform& X_CA,
                     const control::CameraIntrinsics& K) {
  double se = 0.0;
  for (std::size_t i = 0; i < obj.size(); ++i) {
    const control::Vector3d p_C = X_CA * control::Vector3d(obj[i].x, obj[i].y, obj[i].z);
    if (p_C.z() <= 0.0) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d uv = control::project_to_pixels(K, p_C);
    se += (uv - Eigen::Vector2d(img[i].x, img[i].y)).squaredNorm();
  }
  return obj.empty() ? 0.0 : std::sqrt(se / static_cast<double>(obj.size()));
}

Transform mean_pose(const std::vector<Transform>& poses) {
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  control::Vector3d p_sum = control::Vector3d::Zero();
  const Eigen::Quaterniond q0(poses.front().R);
  for (const auto& X : poses) {
    Eigen::Quaterniond q(X.R);
    if (q.coeffs().dot(q0.coeffs()) < 0.0) q.coeffs() = -q.coeffs();
    q_sum += q.coeffs();
    p_sum += X.p;
  }
  Eigen::Quaterniond q_mean;
  q_mean.coeffs() = q_sum.normalized();
  return {q_mean.toRotationMatrix(), p_sum / static_cast<double>(poses.size())};
}

}  // namespace

double normal_angle_rad(const control::Matrix3d& R_CA, const control::Matrix3d& R_CB) noexcept {
  const double c = std::clamp(R_CA.col(2).dot(R_CB.col(2)), -1.0, 1.0);
  return std::acos(c);
}

double rotation_angle_rad(const control::Matrix3d& R_A, const control::Matrix3d& R_B) noexcept {
  const double c = std::clamp(0.5 * ((R_A.transpose() * R_B).trace() - 1.0), -1.0, 1.0);
  return std::acos(c);
}

bool solve_tag_pose(const TagDetection& det, double size_m, const control::CameraIntrinsics& K, TagPose& out) {
  out = TagPose{};
  out.id = det.id;
  const double h = 0.5 * size_m;
  // IPPE_SQUARE's fixed object order (-h,h), (h,h), (h,-h), (-h,-h) in the tag frame G (x right,
  // y up, z out of the tag). Our corner k is s/2 (-1,-1), (1,-1), (1,1), (-1,1), so the image
  // points go in the order 3, 2, 1, 0.
  const std::vector<cv::Point3d> obj{{-h, h, 0.0}, {h, h, 0.0}, {h, -h, 0.0}, {-h, -h, 0.0}};
  std::vector<cv::Point2d> img;
  for (std::size_t k : {3U, 2U, 1U, 0U}) img.emplace_back(det.corners_px[k].x(), det.corners_px[k].y());
  std::vector<cv::Mat> rvecs;
  std::vector<cv::Mat> tvecs;
  cv::Mat errors;
  int n = 0;
  try {
    n = cv::solvePnPGeneric(obj, img, camera_matrix(K), distortion(K), rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE,
                            cv::noArray(), cv::noArray(), errors);
  } catch (const cv::Exception&) {
    return false;
  }
  if (n <= 0) return false;
  n = std::min(n, 2);
  std::array<std::pair<double, Transform>, 2> sols;
  for (int i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    Transform X = from_rvec_tvec(rvecs[ui], tvecs[ui]);
    sols[ui] = {corner_rms_px(obj, img, X, K), X};
  }
  if (n == 2 && sols[1].first < sols[0].first) std::swap(sols[0], sols[1]);
  out.num_solutions = n;
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
    out.reprojection_rms_px[i] = sols[i].first;
    out.X_CG[i] = sols[i].second;
  }
  return true;
}

PlaneEstimate estimate_plane(const control::TagPlane& plane, int plane_index, std::span<const TagDetection> detections,
                             const control::CameraIntrinsics& K, const VoteParams& params) {
  PlaneEstimate est;
  est.plane_index = plane_index;

  // The accepted detections of this plane's ids (strongest of duplicates), with both solutions.
  for (std::size_t li = 0; li < plane.num_tags() && est.num_tags < kMaxTagsPerPlane; ++li) {
    const control::TagSpec& spec = plane.tag(li);
    const TagDetection* best = nullptr;
    for (const auto& d : detections)
      if (d.accepted() && d.id == spec.id && (best == nullptr || d.decision_margin > best->decision_margin)) best = &d;
    if (best == nullptr) continue;
    PlaneTagVote v;
    v.id = spec.id;
    v.layout_index = static_cast<int>(li);
    if (!solve_tag_pose(*best, spec.size_m, K, v.pose)) continue;
    est.tags[est.num_tags++] = v;
  }
  est.num_accepted = static_cast<int>(est.num_tags);
  if (est.num_tags == 0) return est;

  auto X_CP_of = [&](const PlaneTagVote& v, int sol) {
    return v.pose.X_CG[static_cast<std::size_t>(sol)] *
           plane.tag(static_cast<std::size_t>(v.layout_index)).X_PG().inverse();
  };

  // The vote: every solution proposes a normal; count the tags that agree with it.
  int best_votes = -1;
  double best_cost = 0.0;
  control::Vector3d n_win = control::Vector3d::UnitZ();
  for (std::size_t i = 0; i < est.num_tags; ++i) {
    for (int s = 0; s < est.tags[i].pose.num_solutions; ++s) {
      const control::Vector3d n = normal_of(est.tags[i].pose.X_CG[static_cast<std::size_t>(s)]);
      int votes = 0;
      double cost = 0.0;
      for (std::size_t j = 0; j < est.num_tags; ++j) {
        const TagPose& pj = est.tags[j].pose;
        double best_angle = 10.0;
        int best_s = -1;
        for (int t = 0; t < pj.num_solutions; ++t) {
          const double a = std::acos(std::clamp(normal_of(pj.X_CG[static_cast<std::size_t>(t)]).dot(n), -1.0, 1.0));
          if (a < best_angle) {
            best_angle = a;
            best_s = t;
          }
        }
        if (best_s >= 0 && best_angle <= params.agree_angle_rad) {
          ++votes;
          cost += pj.reprojection_rms_px[static_cast<std::size_t>(best_s)];
        }
      }
      if (votes > best_votes || (votes == best_votes && cost < best_cost)) {
        best_votes = votes;
        best_cost = cost;
        n_win = n;
      }
    }
  }

  // The voters, each with its solution nearer the winning normal; their mean plane pose.
  std::vector<Transform> voter_poses;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (std::size_t j = 0; j < est.num_tags; ++j) {
    PlaneTagVote& v = est.tags[j];
    double best_angle = 10.0;
    for (int t = 0; t < v.pose.num_solutions; ++t) {
      const double a = std::acos(std::clamp(normal_of(v.pose.X_CG[static_cast<std::size_t>(t)]).dot(n_win), -1.0, 1.0));
      if (a < best_angle) {
        best_angle = a;
        v.chosen = t;
      }
    }
    v.voted = best_angle <= params.agree_angle_rad;
    if (!v.voted) {
      v.chosen = -1;
      continue;
    }
    voter_poses.push_back(X_CP_of(v, v.chosen));
    const control::TagSpec& spec = plane.tag(static_cast<std::size_t>(v.layout_index));
    const Transform X_PG = spec.X_PG();
    const TagDetection* det = nullptr;
    for (const auto& d : detections)
      if (d.accepted() && d.id == spec.id && (det == nullptr || d.decision_margin > det->decision_margin)) det = &d;
    for (int k = 0; k < 4; ++k) {
      const control::Vector3d p_P = X_PG * spec.corner_G(k);
      obj.emplace_back(p_P.x(), p_P.y(), p_P.z());
      img.emplace_back(det->corners_px[static_cast<std::size_t>(k)].x(),
                       det->corners_px[static_cast<std::size_t>(k)].y());
    }
  }
  est.num_votes = static_cast<int>(voter_poses.size());
  est.X_CP_voted = mean_pose(voter_poses);
  est.X_CP = est.X_CP_voted;
  double rms = corner_rms_px(obj, img, est.X_CP, K);

  if (params.refine) {
    // Levenberg-Marquardt on every voter's corners, started from the voted pose and from the
    // mirror of it (the voters' other solutions): several tags spread over the plane leave no
    // two-fold ambiguity in the joint fit, so the lower error decides where the vote was close
    // (nearly fronto-parallel views, where the two normals are within the noise of each other).
    std::vector<Transform> starts{est.X_CP_voted};
    std::vector<Transform> mirrored;
    for (std::size_t j = 0; j < est.num_tags; ++j) {
      const PlaneTagVote& v = est.tags[j];
      if (v.voted && v.pose.num_solutions == 2) mirrored.push_back(X_CP_of(v, 1 - v.chosen));
    }
    if (!mirrored.empty()) starts.push_back(mean_pose(mirrored));
    for (const Transform& start : starts) {
      cv::Mat rvec;
      cv::Mat tvec;
      to_rvec_tvec(start, rvec, tvec);
      bool ok = false;
      try {
        ok = cv::solvePnP(obj, img, camera_matrix(K), distortion(K), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
      } catch (const cv::Exception&) {
        ok = false;
      }
      if (!ok) continue;
      const Transform X_ref = from_rvec_tvec(rvec, tvec);
      const double rms_ref = corner_rms_px(obj, img, X_ref, K);
      if (rms_ref < rms && X_ref.p.allFinite() && X_ref.R.allFinite() && X_ref.p.z() > 0.0) {
        est.X_CP = X_ref;
        est.refined = true;
        rms = rms_ref;
      }
    }
  }

  for (std::size_t j = 0; j < est.num_tags; ++j) {
    PlaneTagVote& v = est.tags[j];
    const Transform X_PG = plane.tag(static_cast<std::size_t>(v.layout_index)).X_PG();
    // Normal of the tag's best solution, in plane terms, against the final plane normal.
    const control::Matrix3d R_CP_best = v.pose.X_CG[0].R * X_PG.R.transpose();
    v.best_solution_angle_rad = normal_angle_rad(R_CP_best, est.X_CP.R);
  }
  est.rms_px = rms;
  est.X_CG_target = est.X_CP * plane.target.X_PG();
  const double agreement = static_cast<double>(est.num_votes) / static_cast<double>(est.num_accepted);
  const double coverage = std::min(1.0, static_cast<double>(est.num_votes) / 3.0);
  est.confidence = agreement * coverage / (1.0 + rms * rms);
  est.valid = est.num_votes > 0 && est.X_CP.p.allFinite();
  return est;
}

}  // namespace dualarm::vision
