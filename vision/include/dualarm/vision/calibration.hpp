#pragma once
/// @file Camera calibration files (start-up only: allocates, throws).
///
/// Two formats, told apart by the first line:
/// - OpenCV FileStorage YAML (first line `%YAML:1.0`; what OpenCV's calibration samples write):
///   `image_width`, `image_height`, `camera_matrix` and `distortion_coefficients` as
///   `!!opencv-matrix` (3x3 and 1x4/1x5 or 4x1/5x1), read with cv::FileStorage.
/// - ROS `camera_info` YAML (camera_calibration_parsers): `image_width`, `image_height`,
///   `camera_matrix: {rows: 3, cols: 3, data: [...]}`, `distortion_model: plumb_bob` (or absent),
///   `distortion_coefficients: {rows: 1, cols: 5, data: [...]}`; read with yaml-cpp.
/// Both use OpenCV's pixel convention (control/camera.hpp), so the numbers are taken as they are.

#include <dualarm/control/camera.hpp>

#include <string>

namespace dualarm::vision {

/// Reads and checks (fx, fy > 0, finite, size > 0, 4 or 5 distortion coefficients, a camera
/// matrix with zero skew and [0 0 1] last row) a calibration file in either format.
/// @throws std::runtime_error "<file>: <field>: <reason>".
[[nodiscard]] control::CameraIntrinsics load_calibration_file(const std::string& path);

/// Writes `K` as OpenCV FileStorage YAML (cv::FileStorage). @throws std::runtime_error.
void save_calibration_opencv(const std::string& path, const control::CameraIntrinsics& K);

}  // namespace dualarm::vision
