// Calibration files (vision): round trips are exact, and bad files are refused with the file and
// field named. (Tag-layout files: tests/config/test_tag_layout.cpp.)
#include <dualarm/vision/calibration.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace dualarm::vision {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("dualarm_vision_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(CalibrationFiles, OpenCvFileStorageRoundTrip) {
  control::CameraIntrinsics K;
  K.width_px = 1280;
  K.height_px = 720;
  K.fx_px = 912.25;
  K.fy_px = 910.5;
  K.cx_px = 641.125;
  K.cy_px = 362.75;
  K.distortion = {-0.11, 0.07, 0.0012, -0.0007, -0.01};
  const std::string path = temp_path("cv.yaml");
  save_calibration_opencv(path, K);
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "%YAML:1.0");  // really OpenCV's format
  const control::CameraIntrinsics L = load_calibration_file(path);
  EXPECT_EQ(L.width_px, K.width_px);
  EXPECT_EQ(L.height_px, K.height_px);
  EXPECT_DOUBLE_EQ(L.fx_px, K.fx_px);
  EXPECT_DOUBLE_EQ(L.fy_px, K.fy_px);
  EXPECT_DOUBLE_EQ(L.cx_px, K.cx_px);
  EXPECT_DOUBLE_EQ(L.cy_px, K.cy_px);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(L.distortion[i], K.distortion[i]);
  std::remove(path.c_str());
}

TEST(CalibrationFiles, RosCameraInfo) {
  const std::string path = temp_path("ros.yaml");
  write(path, R"(image_width: 640
image_height: 480
camera_name: wrist_left
camera_matrix:
  rows: 3
  cols: 3
  data: [551.2, 0, 318.4, 0, 550.7, 241.9, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.02, 0.001, 0.002, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [551.2, 0, 318.4, 0, 0, 550.7, 241.9, 0, 0, 0, 1, 0]
)");
  const control::CameraIntrinsics K = load_calibration_file(path);
  EXPECT_EQ(K.width_px, 640);
  EXPECT_DOUBLE_EQ(K.fx_px, 551.2);
  EXPECT_DOUBLE_EQ(K.cy_px, 241.9);
  EXPECT_DOUBLE_EQ(K.distortion[3], 0.002);
  // A broken one: a 2x3 camera matrix.
  write(path,
        "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 2, cols: 3, data: [1, 0, 0, 0, 1, 0]}\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n");
  try {
    (void)load_calibration_file(path);
    ADD_FAILURE() << "accepted a 2x3 camera matrix";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("camera_matrix"), std::string::npos) << e.what();
  }
  write(path,
        "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [-5, 0, 1, 0, 5, 1, 0, 0, 1]}\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n");
  EXPECT_THROW((void)load_calibration_file(path), std::runtime_error);
  std::remove(path.c_str());
  EXPECT_THROW((void)load_calibration_file("/nonexistent/cal.yaml"), std::runtime_error);
}

}  // namespace
}  // namespace dualarm::vision
