#pragma once
// Test scenes: a tag plane placed in front of a simulated camera.
#include <dualarm/control/types.hpp>

#include <Eigen/Geometry>

namespace dualarm::vision::test {

/// The plane pose in C for a plane `distance_m` in front of the camera, its centre at
/// (offset_x_m, offset_y_m) off the optical axis, facing the camera and upright (y_P up in the
/// image) but turned by `roll_rad` about the optical axis, then tilted by `tilt_rad` about the
/// in-plane axis at `tilt_axis_rad` from x_P.
inline control::Transform view_of_plane(double distance_m, double tilt_rad, double tilt_axis_rad = 0.0,
                                        double offset_x_m = 0.0, double offset_y_m = 0.0, double roll_rad = 0.0) {
  control::Matrix3d R0;
  R0 << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // z_P toward the camera, x_P right, y_P up
  R0 = Eigen::AngleAxisd(roll_rad, control::Vector3d::UnitZ()).toRotationMatrix() * R0;
  const control::Vector3d axis(std::cos(tilt_axis_rad), std::sin(tilt_axis_rad), 0.0);
  control::Transform X_CP;
  X_CP.R = R0 * Eigen::AngleAxisd(tilt_rad, axis).toRotationMatrix();
  X_CP.p = control::Vector3d(offset_x_m, offset_y_m, distance_m);
  return X_CP;
}

}  // namespace dualarm::vision::test
