// The cycle is real-time safe over the wire too: the grasp cycle reading the robot's state and
// both F/T sensors through the real UDP drivers (HscRobotLink, RdtFtPort) and sending its
// increments through them, against the simulator behind the HSC bridge and the RDT servers on
// their own thread (WireRig), makes no heap allocation, no free and takes no mutex on the cycle
// thread, also while corrupted, duplicated, reordered and spoofed datagrams arrive and are
// dropped. Only the cycle thread is tracked (the simulator stands for the robot and the sensors).
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/config/object.hpp>
#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>
#include <dualarm/firmware/timing.hpp>
#include <dualarm/sim/wire_rig.hpp>
#include <dualarm/hostsim/grasp_world.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

namespace dualarm::rt_test {
namespace {

using control::Arm;
using control::kArms;
using control::Transform;
using control::Vector3d;

TEST(ZeroAllocWire, GraspCycleThroughTheUdpDriversWithWireFaults) {
  const control::DualArmModel model(control::sda10_params());
  const config::ObjectParams object = config::built_in_object("cardboard_box");
  control::KinematicsData kin;
  control::forward_kinematics(model, model.q_home(), kin);
  const Vector3d mid = 0.5 * (kin.X_BT[0].p + kin.X_BT[1].p);
  const Vector3d c_mid_O = 0.5 * (object.contacts[0].p_O + object.contacts[1].p_O);
  const Transform X_BO0{control::Matrix3d::Identity(), mid - c_mid_O};
  hostsim::GraspWorldParams wp;
  hostsim::GraspWorld world(model, object, wp, model.q_home(), X_BO0);

  sim::WireRigOptions wo;
  wo.loss_cycles = 250;  // this host is not real-time (see tests/wire/test_wire_sim.cpp)
  for (const char* f : {"wire-corrupt@1", "wire-duplicate@1", "wire-reorder@1", "wire-spoof@1"})
    wo.faults.push_back(sim::parse_fault(f));
  sim::WireRig rig(world, &world, wo);

  firmware::GraspCycleOptions o;
  o.squeeze.gain_m_s_n = 8e-4;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    o.X_FS[a] = world.X_FS(arm);
    o.tools[a] = world.tool_load(arm);
  }
  o.g_B = wp.physics.gravity_B;
  o.cycle.control.period_s = wp.plant.period_s;
  o.monitor.period_s = wp.plant.period_s;
  o.cycle.stale_cycles_max = 250;
  auto core = std::make_unique<firmware::CycleCore>(model, rig.link(), o.cycle.stale_cycles_max, nullptr);
  auto cycle = std::make_unique<firmware::GraspCycle>(*core, rig.ft(), o);

  rig.start();
  ASSERT_TRUE(core->initialize());
  cycle->start();
  firmware::PeriodicTimer timer(2'000'000);
  timer.start();
  firmware::CycleClock clock;
  clock.period_us = 2000.0;
  // Warm-up: the first cycles (first packets, first contact with the statics of the drivers).
  for (int n = 0; n < 50; ++n) {
    (void)timer.wait_next();
    clock.t_s = n * 0.002;
    (void)cycle->step(clock, true);
  }
  cycle->start_approach(X_BO0);
  AllocationCounts total;
  int ok_reads = 0;
  for (int n = 50; n < 1550; ++n) {  // 3 s: the approach, faults on the wire from 1 s
    (void)timer.wait_next();
    clock.t_s = n * 0.002;
    start_tracking();
    const firmware::GraspCycleResult r = cycle->step(clock, true);
    const AllocationCounts c = stop_tracking();
    total.malloc_calls += c.malloc_calls;
    total.free_calls += c.free_calls;
    total.new_calls += c.new_calls;
    total.delete_calls += c.delete_calls;
    total.mutex_locks += c.mutex_locks;
    ok_reads += r.base.read_status == control::LinkStatus::kOk;
    ASSERT_EQ(r.base.fault, firmware::CycleFault::kNone) << n;
  }
  rig.stop();
  EXPECT_TRUE(total.clean()) << "malloc " << total.malloc_calls << ", free " << total.free_calls << ", new "
                             << total.new_calls << ", delete " << total.delete_calls << ", mutex " << total.mutex_locks;
  if (!total.clean()) print_first_event(stderr);
  const sim::WireSummary w = rig.summary();
  // The faults really happened on the cycle's reads (so the drop paths ran inside the region).
  EXPECT_GT(w.link.malformed, 5u);
  EXPECT_GT(w.link.duplicates, 20u);
  EXPECT_GT(w.link.foreign, 500u);
  EXPECT_GT(w.ft[0].foreign, 500u);
  EXPECT_GT(ok_reads, 1000);
}

}  // namespace
}  // namespace dualarm::rt_test
