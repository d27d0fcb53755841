// GraspWorld reports the sensor frame it simulates (regression: X_FS() used to be the identity
// because the member was re-initialised after the constructor's initialiser list wrote it).
#include <dualarm/config/object.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/hostsim/grasp_world.hpp>

#include <gtest/gtest.h>

namespace dualarm::hostsim {
namespace {

TEST(GraspWorldFrames, SensorFrameIsTheConfiguredOffsetAlongTheFlange) {
  const control::DualArmModel model(control::sda10_params());
  GraspWorldParams p;
  p.sensor_offset_m = 0.0157;
  const GraspWorld w(model, config::built_in_object("cardboard_box"), p, model.q_home(),
                     control::Transform{control::Matrix3d::Identity(), control::Vector3d(0.55, 0.0, 0.9)});
  for (control::Arm arm : control::kArms) {
    EXPECT_NEAR(w.X_FS(arm).p.z(), 0.0157, 1e-15);
    EXPECT_NEAR(w.X_FS(arm).p.head<2>().norm(), 0.0, 1e-15);
    EXPECT_TRUE(w.X_FS(arm).R.isIdentity(1e-15));
  }
}

}  // namespace
}  // namespace dualarm::hostsim
