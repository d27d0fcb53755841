// Properties of the object and contact physics: rest on the table, squeeze equilibrium from the
// stiffness curve, lifting by friction (and slipping when friction is short), free flight and
// torque-free rotation, energy that never grows, the loose mass hitting the container walls, the
// loose ball's mass, sub-step independence. The objects' data sheets and files:
// tests/config/test_object.cpp.
#include <dualarm/config/object.hpp>
#include <dualarm/hostsim/grasp_physics.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace dualarm::hostsim {
namespace {

using config::built_in_object;
using config::built_in_object_names;
using config::ContactPlane;
using config::ObjectParams;
using config::with_loose_ball;
using config::with_plate;
using control::Arm;
using control::Matrix3d;
using control::Transform;
using control::Vector3d;
using control::Vector6d;

constexpr double kDt = 0.002;  // the 500 Hz cycle
constexpr double kG = 9.81;

// A rotation whose z axis is `z` (unit).
Matrix3d frame_with_z(const Vector3d& z) {
  const Vector3d seed = std::abs(z.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitZ();
  const Vector3d x = (seed - seed.dot(z) * z).normalized();
  Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

// Pad i at contact i of the object at its current pose, pushed in by `d` [m] (z_T = -n).
Transform pad_at_contact(const RigidObjectPhysics& sim, int i, double d) {
  const Transform X = sim.X_BO();
  const ContactPlane& c = sim.object().contacts[static_cast<std::size_t>(i)];
  const Vector3d n = X.R * c.n_O;
  return {frame_with_z(-n), X * c.p_O - d * n};
}

// Drives both pads for `seconds`: pad i at X0[i] translated by offset(t) plus `squeeze(t)` along
// its own z_T; velocities by central differences of the same motion.
using Offset = std::function<Vector3d(double)>;
using Squeeze = std::function<double(double)>;
struct Drive {
  std::array<Transform, 2> X0;
  Offset offset = [](double) { return Vector3d::Zero(); };
  Squeeze squeeze = [](double) { return 0.0; };
  double t = 0.0;

  std::array<Transform, 2> poses(double time) const {
    std::array<Transform, 2> X = X0;
    for (std::size_t i = 0; i < 2; ++i) X[i].p += offset(time) + squeeze(time) * X0[i].R.col(2);
    return X;
  }
  template <class PerStep>
  void run(GraspPhysics& sim, double seconds, PerStep per_step) {
    const auto n = static_cast<int>(std::lround(seconds / kDt));
    for (int k = 0; k < n; ++k) {
      t += kDt;
      const auto X = poses(t);
      const auto Xa = poses(t - 1e-4);
      const auto Xb = poses(t + 1e-4);
      std::array<Vector6d, 2> V;
      for (std::size_t i = 0; i < 2; ++i) V[i] << Vector3d::Zero(), (Xb[i].p - Xa[i].p) / 2e-4;
      sim.step(X, V, kDt);
      per_step();
    }
  }
  void run(GraspPhysics& sim, double seconds) {
    run(sim, seconds, [] {});
  }
};

// A ramp from 0 to `d` over `T` seconds, then constant.
Squeeze ramp(double d, double T) {
  return [d, T](double t) { return d * std::min(1.0, t / T); };
}

Transform object_pose() { return {Matrix3d::Identity(), Vector3d(0.6, 0.0, 0.9)}; }

// Pads placed at the surfaces of `sim`'s object (zero penetration), then squeezed to `d`.
Drive squeeze_drive(const RigidObjectPhysics& sim, double d) {
  Drive drive;
  drive.X0 = {pad_at_contact(sim, 0, 0.0), pad_at_contact(sim, 1, 0.0)};
  drive.squeeze = ramp(d, 0.3);
  return drive;
}

double rotation_angle(const Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

// --------------------------------------------------------------------------------------------
// Rest, squeeze, lift, slip.

TEST(GraspPhysics, AtRestOnTheSupportEachObjectStaysPutWithOpenContacts) {
  for (const auto& name : built_in_object_names()) {
    SCOPED_TRACE(name);
    RigidObjectPhysics sim(built_in_object(name));
    sim.reset(object_pose());
    Drive drive;  // pads half a metre away, still
    drive.X0 = {pad_at_contact(sim, 0, -0.5), pad_at_contact(sim, 1, -0.5)};
    drive.run(sim, 5.0);
    EXPECT_LT((sim.X_BO().p - object_pose().p).norm(), 1e-6);
    EXPECT_LT(rotation_angle(sim.X_BO().R.transpose() * object_pose().R), 1e-6);
    EXPECT_TRUE(sim.on_support());
    for (Arm arm : control::kArms) {
      EXPECT_FALSE(sim.contact(arm).in_contact);
      EXPECT_EQ(sim.wrench_on_pad_B(arm), Vector6d::Zero());
    }
  }
}

TEST(GraspPhysics, SqueezeForceFollowsTheCurveEqualAndOppositeOnBothPads) {
  for (const auto& name : built_in_object_names()) {
    SCOPED_TRACE(name);
    const ObjectParams obj = built_in_object(name);
    RigidObjectPhysics sim(obj);
    sim.reset(object_pose());
    // The penetration where the curve gives 30 N.
    double d = 0.0;
    while (obj.stiffness->force_n(d) < 30.0) d += 1e-6;
    Drive drive = squeeze_drive(sim, d);
    drive.run(sim, 1.5);
    const Vector6d wL = sim.wrench_on_pad_B(Arm::kLeft);
    const Vector6d wR = sim.wrench_on_pad_B(Arm::kRight);
    for (Arm arm : control::kArms) {
      const ContactState& c = sim.contact(arm);
      EXPECT_TRUE(c.in_contact);
      EXPECT_NEAR(c.normal_force_n, obj.stiffness->force_n(c.penetration_m), 0.01);
      EXPECT_NEAR(c.normal_force_n, 30.0, 0.3);  // the object stayed centred
      EXPECT_LT(c.slip_distance_m, 1e-6);
    }
    // Equal and opposite along the squeeze axis; for the parallel objects, equal and opposite.
    const Vector3d axis = (sim.X_BO().R * (obj.contacts[0].p_O - obj.contacts[1].p_O)).normalized();
    EXPECT_NEAR(wL.tail<3>().dot(axis), -wR.tail<3>().dot(axis), 0.05);
    EXPECT_GT(wL.tail<3>().dot(axis), 25.0);  // the object pushes the left pad outward (+axis)
    if (obj.contacts[0].n_O.dot(obj.contacts[1].n_O) < -1.0 + 1e-12) {
      EXPECT_LT((wL.tail<3>() + wR.tail<3>()).norm(), 0.05);
    }
    EXPECT_TRUE(sim.on_support());
  }
}

TEST(GraspPhysics, LiftWithEnoughSqueezeCarriesTheWeightWithoutSlip) {
  for (const auto& name : built_in_object_names()) {
    SCOPED_TRACE(name);
    const ObjectParams obj = built_in_object(name);
    RigidObjectPhysics sim(obj);
    sim.reset(object_pose());
    double d = 0.0;
    while (obj.stiffness->force_n(d) < 30.0) d += 1e-6;
    ASSERT_GT(2.0 * *obj.friction_mu * 30.0, 2.0 * sim.total_mass_kg() * kG);  // margin 2
    Drive drive = squeeze_drive(sim, d);
    drive.run(sim, 1.0);
    const double z0 = sim.X_BO().p.z();
    const double t0 = drive.t;
    drive.offset = [t0](double t) {  // up 10 cm at 0.1 m/s, smooth
      const double s = std::clamp((t - t0) / 1.0, 0.0, 1.0);
      return Vector3d(0, 0, 0.1 * (3 * s * s - 2 * s * s * s));
    };
    drive.run(sim, 2.0);
    EXPECT_FALSE(sim.on_support());
    EXPECT_NEAR(sim.X_BO().p.z() - z0, 0.1, 1e-3);
    const double fz = sim.wrench_on_pad_B(Arm::kLeft)[5] + sim.wrench_on_pad_B(Arm::kRight)[5];
    EXPECT_NEAR(-fz, sim.total_mass_kg() * kG, 0.01 * sim.total_mass_kg() * kG);
    for (Arm arm : control::kArms) {
      EXPECT_LT(sim.contact(arm).slip_distance_m, 1e-4);
      EXPECT_FALSE(sim.contact(arm).slipping);
    }
  }
}

TEST(GraspPhysics, TooLittleSqueezeSlipsAndTheObjectStaysBehind) {
  const ObjectParams obj = built_in_object("cardboard_box");
  RigidObjectPhysics sim(obj);
  sim.reset(object_pose());
  const double d = 0.0005;  // 2 N per pad: 2 mu F_n = 3.2 N < m g = 4.96 N
  ASSERT_LT(2.0 * *obj.friction_mu * obj.stiffness->force_n(d), obj.mass_kg * kG);
  Drive drive = squeeze_drive(sim, d);
  drive.run(sim, 0.5);
  const double z0 = sim.X_BO().p.z();
  const double t0 = drive.t;
  drive.offset = [t0](double t) { return Vector3d(0, 0, 0.05 * std::clamp(t - t0, 0.0, 1.0)); };
  bool slipped = false;
  drive.run(sim, 0.8, [&] { slipped = slipped || sim.contact(Arm::kLeft).slipping; });
  EXPECT_TRUE(slipped);
  EXPECT_GT(sim.contact(Arm::kLeft).slip_distance_m, 0.03);
  EXPECT_LT(sim.X_BO().p.z() - z0, 0.005);  // the pads rose 4 cm; the object did not follow
}

TEST(GraspPhysics, FrictionScaledDownWhileLiftedDropsTheObject) {
  const ObjectParams obj = built_in_object("cooler");
  RigidObjectPhysics sim(obj);
  sim.reset(object_pose());
  Drive drive = squeeze_drive(sim, 0.002);  // 60 N
  drive.run(sim, 0.6);
  const double t0 = drive.t;
  drive.offset = [t0](double t) { return Vector3d(0, 0, 0.1 * std::clamp(t - t0, 0.0, 1.0)); };
  drive.run(sim, 1.2);
  ASSERT_FALSE(sim.on_support());
  const double z_held = sim.X_BO().p.z();
  const double slip0 = sim.contact(Arm::kLeft).slip_distance_m;
  EXPECT_LT(slip0, 1e-4);
  sim.set_friction_scale(0.05);  // 2 mu F_n = 3.6 N < 13.1 N
  bool slipped = false;
  drive.run(sim, 0.1, [&] { slipped = slipped || sim.contact(Arm::kRight).slipping; });
  EXPECT_TRUE(slipped);
  EXPECT_LT(sim.V_BO()[5], -0.1);  // falling
  drive.run(sim, 0.4);
  EXPECT_LT(sim.X_BO().p.z(), z_held - 0.05);
  EXPECT_GT(sim.contact(Arm::kLeft).slip_distance_m - slip0, 0.05);
}

TEST(GraspPhysics, StiffnessScaleCrushesAndExternalForcePushesTheObject) {
  const ObjectParams obj = built_in_object("cardboard_box");
  RigidObjectPhysics sim(obj);
  sim.reset(object_pose());
  Drive drive = squeeze_drive(sim, 0.006);
  drive.run(sim, 0.5);
  const double t0 = drive.t;
  drive.offset = [t0](double t) { return Vector3d(0, 0, 0.05 * std::clamp(t - t0, 0.0, 1.0)); };
  drive.run(sim, 1.5);
  ASSERT_FALSE(sim.on_support());
  const double F0 = sim.contact(Arm::kLeft).normal_force_n;
  sim.set_stiffness_scale(0.5);
  drive.run(sim, 0.5);
  EXPECT_NEAR(sim.contact(Arm::kLeft).normal_force_n, 0.5 * F0, 0.01 * F0);
  sim.set_stiffness_scale(1.0);
  // Lifted: a push toward the left pad loads it more and the right pad less, by the push in sum.
  sim.set_external_force_B(Vector3d(0, 10, 0), sim.X_BO().p);
  drive.run(sim, 1.0);
  const double dF = sim.contact(Arm::kLeft).normal_force_n - sim.contact(Arm::kRight).normal_force_n;
  EXPECT_NEAR(dF, 10.0, 0.5);
}

// --------------------------------------------------------------------------------------------
// Rigid-body sanity.

TEST(GraspPhysics, FreeFlightFollowsTheParabola) {
  PhysicsParams pp;
  pp.support_enabled = false;
  RigidObjectPhysics sim(built_in_object("plastic_tub"), pp);
  sim.reset(object_pose());
  Vector6d V0;
  V0 << 0, 0, 0, 1.0, -0.5, 2.0;
  sim.set_state(object_pose(), V0);
  const Vector3d p0 = sim.X_BO().p;
  Drive drive;
  drive.X0 = {pad_at_contact(sim, 0, -1.0), pad_at_contact(sim, 1, -1.0)};
  const double T = 0.5;
  drive.run(sim, T);
  const Vector3d g(0, 0, -kG);
  const Vector3d expected = p0 + V0.tail<3>() * T + 0.5 * g * T * T;
  // Semi-implicit Euler's exact error on a constant acceleration: g T h / 2.
  EXPECT_LT((sim.X_BO().p - expected).norm(), 0.5 * kG * T * pp.substep_s + 1e-9);
  EXPECT_LT((sim.V_BO().tail<3>() - (V0.tail<3>() + g * T)).norm(), 1e-9);
  EXPECT_FALSE(sim.on_support());
}

TEST(GraspPhysics, TorqueFreeSpinConservesAngularMomentum) {
  PhysicsParams pp;
  pp.support_enabled = false;
  pp.gravity_B.setZero();
  ObjectParams obj = with_plate(built_in_object("cooler"));  // asymmetric, products of inertia
  RigidObjectPhysics sim(obj, pp);
  sim.reset(object_pose());
  Vector6d V0;
  V0 << 1.0, 2.0, 3.0, 0, 0, 0;
  sim.set_state(object_pose(), V0);
  const Vector3d L0 = sim.angular_momentum_B();
  const double E0 = sim.mechanical_energy_j();
  Drive drive;
  drive.X0 = {pad_at_contact(sim, 0, -1.0), pad_at_contact(sim, 1, -1.0)};
  drive.run(sim, 2.0);
  EXPECT_LT((sim.angular_momentum_B() - L0).norm() / L0.norm(), 1e-6);
  // Not about a principal axis: omega moves (the gyroscopic term at work) ...
  EXPECT_GT((sim.V_BO().head<3>() - V0.head<3>()).norm(), 0.1);
  // ... and L = R I R^T omega holds with the new orientation.
  const Matrix3d R = sim.X_BO().R;
  EXPECT_LT((R * sim.body().I_Cm_O * R.transpose() * sim.V_BO().head<3>() - L0).norm(), 1e-9 * L0.norm());
  EXPECT_NEAR(sim.mechanical_energy_j(), E0, 0.01 * E0);
}

TEST(GraspPhysics, EnergyNeverGrowsWhenDroppedOrHeld) {
  for (const auto& name : built_in_object_names()) {
    SCOPED_TRACE(name);
    const ObjectParams obj = built_in_object(name);
    RigidObjectPhysics sim(obj);
    sim.reset(object_pose());
    Transform X = object_pose();
    X.p.z() += 0.03;  // 3 cm above the table
    X.R = Eigen::AngleAxisd(0.05, Vector3d(1, 1, 0).normalized()).toRotationMatrix();
    sim.set_state(X, Vector6d::Zero());
    const double E0 = sim.mechanical_energy_j();
    Drive drive;
    drive.X0 = {pad_at_contact(sim, 0, -0.5), pad_at_contact(sim, 1, -0.5)};
    double E_max = -1e300;
    drive.run(sim, 2.5, [&] { E_max = std::max(E_max, sim.mechanical_energy_j()); });
    EXPECT_LE(E_max, E0 + 1e-4);
    EXPECT_TRUE(sim.on_support());
    EXPECT_LT(sim.V_BO().norm(), 1e-3);  // came to rest
  }
  // Held between the pads after a jerky lift: the oscillation decays, energy never grows.
  RigidObjectPhysics sim(built_in_object("large_ball"));
  sim.reset(object_pose());
  Drive drive = squeeze_drive(sim, 0.010);
  drive.run(sim, 0.5);
  const double t0 = drive.t;
  drive.offset = [t0](double t) { return Vector3d(0, 0, t > t0 ? 0.05 : 0.0); };  // a jump
  drive.run(sim, 0.1);
  const double E1 = sim.mechanical_energy_j();
  double E_max = -1e300;
  drive.run(sim, 1.0, [&] { E_max = std::max(E_max, sim.mechanical_energy_j()); });
  EXPECT_LE(E_max, E1 + 0.05 * std::abs(E1 - sim.mechanical_energy_j()) + 1e-6);
  EXPECT_LT(sim.V_BO().norm(), 1e-3);
}

TEST(GraspPhysics, DeterministicRuns) {
  const auto run = [] {
    RigidObjectPhysics sim(with_loose_ball(built_in_object("plastic_bucket")));
    sim.reset(object_pose());
    Drive drive = squeeze_drive(sim, 0.004);
    drive.run(sim, 0.5);
    drive.offset = [](double t) { return Vector3d(0, 0.05 * std::sin(6 * t), 0.02 * t); };
    drive.run(sim, 1.0);
    return std::make_pair(sim.X_BO().p, sim.wrench_on_pad_B(Arm::kLeft));
  };
  const auto a = run();
  const auto b = run();
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
}

// --------------------------------------------------------------------------------------------
// The loose ball (Fig. 22).

// Lifts the object with a 50 N squeeze and shakes it along the squeeze axis; returns the largest
// deviation of the left pad's normal force from the squeeze and counts wall impacts.
double shake(RigidObjectPhysics& sim, std::uint64_t& impacts) {
  sim.reset(object_pose());
  Drive drive = squeeze_drive(sim, 0.0045);  // ~60 N on the bucket
  drive.run(sim, 0.5);
  double t0 = drive.t;
  drive.offset = [t0](double t) { return Vector3d(0, 0, 0.05 * std::clamp(t - t0, 0.0, 1.0)); };
  drive.run(sim, 1.5);
  EXPECT_FALSE(sim.on_support());
  const double F_ref = sim.contact(Arm::kLeft).normal_force_n;
  t0 = drive.t;
  const double A = 0.1, w = 2.0 * std::numbers::pi * 0.5;  // from rest: y = A (1 - cos w t)
  drive.offset = [t0, A, w](double t) { return Vector3d(0, A * (1.0 - std::cos(w * (t - t0))), 0.05); };
  double dev = 0.0;
  drive.run(sim, 4.0, [&] {
    dev = std::max(dev, std::abs(sim.contact(Arm::kLeft).normal_force_n - F_ref));
    EXPECT_TRUE(sim.contact(Arm::kLeft).in_contact);
  });
  impacts = sim.wall_impacts();
  return dev;
}

TEST(GraspPhysics, LooseBallHitsTheWallsAndSpikesThePadForce) {
  const ObjectParams bucket = built_in_object("plastic_bucket");
  RigidObjectPhysics with_ball(with_loose_ball(bucket));
  RigidObjectPhysics without(bucket);
  std::uint64_t impacts = 0, none = 0;
  const double dev_ball = shake(with_ball, impacts);
  const double dev_plain = shake(without, none);
  EXPECT_GE(impacts, 2U);
  EXPECT_EQ(none, 0U);
  EXPECT_GT(dev_ball, 3.0 * dev_plain);
  EXPECT_LE(std::abs(with_ball.sliding_offset_m()), with_ball.object().sliding_mass->half_travel_m + 0.01);
}

TEST(GraspPhysics, LooseBallOnTheTableRestsAndRollsDownATilt) {
  RigidObjectPhysics sim(with_loose_ball(built_in_object("plastic_bucket")));
  Transform X = object_pose();
  sim.reset(X);
  Drive drive;
  drive.X0 = {pad_at_contact(sim, 0, -0.5), pad_at_contact(sim, 1, -0.5)};
  drive.run(sim, 1.0);
  EXPECT_NEAR(sim.sliding_offset_m(), 0.0, 1e-9);
  EXPECT_EQ(sim.wall_impacts(), 0U);
  // Lifted held tilted: the ball rolls to the lower wall and stays there.
  PhysicsParams pp;
  pp.support_enabled = false;
  RigidObjectPhysics held(with_loose_ball(built_in_object("plastic_bucket")), pp);
  X.R = Eigen::AngleAxisd(0.2, Vector3d::UnitX()).toRotationMatrix();  // +y_O end goes up
  held.reset(X);
  Drive squeeze = squeeze_drive(held, 0.0045);
  squeeze.run(held, 3.0);
  EXPECT_LT(held.sliding_offset_m(), -held.object().sliding_mass->half_travel_m);
  EXPECT_GE(held.wall_impacts(), 1U);
}

// --------------------------------------------------------------------------------------------
// Objects (their data sheets and files: tests/config/test_object.cpp).

TEST(Objects, LooseBallCountsInTheTotalMass) {
  RigidObjectPhysics sim(with_loose_ball(built_in_object("plastic_bucket")));
  EXPECT_NEAR(sim.total_mass_kg(), 1.98, 1e-12);
}

TEST(Objects, ConstructorRejectsInvalidObjects) {
  ObjectParams p = built_in_object("cooler");
  p.friction_mu = -1;
  EXPECT_THROW(RigidObjectPhysics{p}, std::invalid_argument);
  PhysicsParams pp;
  pp.substep_s = 0;
  EXPECT_THROW((RigidObjectPhysics{built_in_object("cooler"), pp}), std::invalid_argument);
}

// A data sheet may leave the contact stiffness and the friction out; the simulator's contacts are
// made of them, so it refuses such an object naming the field.
TEST(Objects, TheSimulatorNeedsTheOptionalContactParameters) {
  ObjectParams p = built_in_object("cooler");
  p.stiffness.reset();
  try {
    RigidObjectPhysics sim{p};
    ADD_FAILURE() << "an object without a stiffness curve was simulated";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stiffness_curve"), std::string::npos) << e.what();
  }
  p = built_in_object("cooler");
  p.friction_mu.reset();
  try {
    RigidObjectPhysics sim{p};
    ADD_FAILURE() << "an object without a friction coefficient was simulated";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("friction_mu"), std::string::npos) << e.what();
  }
}

// --------------------------------------------------------------------------------------------
// Numerics.

double equilibrium_squeeze(double substep_s, double dt_scale) {
  PhysicsParams pp;
  pp.substep_s = substep_s;
  RigidObjectPhysics sim(built_in_object("plastic_tub"), pp);
  sim.reset(object_pose());
  Drive drive = squeeze_drive(sim, 0.006);
  const auto X = drive.poses(1.0);
  const std::array<Vector6d, 2> V{Vector6d::Zero(), Vector6d::Zero()};
  // Ramp then hold with steps of dt_scale * 2 ms.
  const double dt = kDt * dt_scale;
  for (double t = dt; t < 1.5; t += dt) sim.step(drive.poses(t), V, dt);
  (void)X;
  return sim.contact(Arm::kLeft).normal_force_n;
}

TEST(GraspPhysics, SubstepAndCycleIndependence) {
  const double F = equilibrium_squeeze(0.25e-3, 1.0);
  EXPECT_GT(F, 40.0);
  EXPECT_NEAR(equilibrium_squeeze(0.125e-3, 1.0), F, 0.01 * F);
  EXPECT_NEAR(equilibrium_squeeze(0.25e-3, 0.5), F, 0.01 * F);
}

}  // namespace
}  // namespace dualarm::hostsim
