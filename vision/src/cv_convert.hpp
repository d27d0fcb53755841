#pragma once
// Conversions between dualarm's plain types and OpenCV's (private to vision/src).
#include <dualarm/control/camera.hpp>
#include <dualarm/control/types.hpp>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace dualarm::vision {

inline cv::Matx33d camera_matrix(const control::CameraIntrinsics& K) {
  return {K.fx_px, 0.0, K.cx_px, 0.0, K.fy_px, K.cy_px, 0.0, 0.0, 1.0};
}

inline cv::Mat distortion(const control::CameraIntrinsics& K) {
  cv::Mat d(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) d.at<double>(0, i) = K.distortion[static_cast<std::size_t>(i)];
  return d;
}

inline control::Transform from_rvec_tvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Mat r64;
  cv::Mat t64;
  rvec.convertTo(r64, CV_64F);
  tvec.convertTo(t64, CV_64F);
  cv::Rodrigues(r64, R);
  control::Transform X;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) X.R(i, j) = R.at<double>(i, j);
    X.p[i] = t64.at<double>(i);
  }
  return X;
}

inline void to_rvec_tvec(const control::Transform& X, cv::Mat& rvec, cv::Mat& tvec) {
  cv::Mat R(3, 3, CV_64F);
  tvec.create(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = X.R(i, j);
    tvec.at<double>(i) = X.p[i];
  }
  cv::Rodrigues(R, rvec);
}

}  // namespace dualarm::vision
