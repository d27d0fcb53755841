// The cycle is real-time safe: thousands of full control cycles, through both runners and the
// jitter payload, make no heap allocation, no free and take no mutex on the cycle thread.
// STYLE.md sec. 4 (Drake's limit_malloc); the interposer is tests/rt/alloc_interposer.cpp.
#include "alloc_interposer.hpp"
#include "rt_helpers.hpp"

#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/task_control.hpp>
#include <dualarm/firmware/executive.hpp>
#include <dualarm/firmware/runner.hpp>
#include <dualarm/sim/payload.hpp>
#include <dualarm/sim/reach_sim.hpp>
#include <dualarm/firmware/telemetry.hpp>
#include <dualarm/hostsim/simulated_robot.hpp>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace dualarm::rt_test {

namespace {

using control::Arm;
using control::kArms;
using firmware::ControlCycle;
using firmware::CycleClock;
using firmware::CycleResult;
using firmware::TelemetryRing;

// ---------------------------------------------------------------------------------------------
// Self-tests: the interposer can fail.

TEST(AllocInterposer, IsInstalled) {
  EXPECT_TRUE(mutex_interposed());
#if defined(DUALARM_SANITIZE) || defined(__SANITIZE_ADDRESS__)
  EXPECT_FALSE(malloc_interposed()) << "under ASan malloc must be left to ASan";
#else
  EXPECT_TRUE(malloc_interposed());
#endif
}

TEST(AllocInterposer, CountsNew) {
  ScopedAllocationTracking t;
  int* p = new int(7);
  escape(p);
  delete p;
  const AllocationCounts c = t.stop();
  EXPECT_EQ(c.new_calls, 1u) << c;
  EXPECT_EQ(c.delete_calls, 1u) << c;
  EXPECT_EQ(c.malloc_calls, 0u) << "operator new must not be counted twice: " << c;
  EXPECT_EQ(c.mutex_locks, 0u) << c;
}

TEST(AllocInterposer, CountsVectorAndString) {
  {
    ScopedAllocationTracking t;
    {
      std::vector<int> v(10);
      escape(v.data());
    }
    const AllocationCounts c = t.stop();
    EXPECT_EQ(c.new_calls, 1u) << c;
    EXPECT_EQ(c.delete_calls, 1u) << c;
  }
  {
    ScopedAllocationTracking t;
    {
      std::string s(100, 'x');  // beyond the small-string buffer
      escape(s.data());
    }
    const AllocationCounts c = t.stop();
    EXPECT_EQ(c.new_calls, 1u) << c;
    EXPECT_EQ(c.delete_calls, 1u) << c;
  }
}

TEST(AllocInterposer, CountsAlignedAndNothrowNew) {
  struct alignas(64) Wide {
    double x[8];
  };
  ScopedAllocationTracking t;
  Wide* w = new Wide{};
  escape(w);
  delete w;
  int* a = new (std::nothrow) int[3];
  escape(a);
  delete[] a;
  const AllocationCounts c = t.stop();
  EXPECT_EQ(c.new_calls, 2u) << c;
  EXPECT_EQ(c.delete_calls, 2u) << c;
}

TEST(AllocInterposer, CountsMalloc) {
  ScopedAllocationTracking t;
  void* p = std::malloc(16);
  escape(p);
  std::free(p);
  void* q = std::calloc(4, 8);
  escape(q);
  q = std::realloc(q, 64);
  escape(q);
  std::free(q);
  const AllocationCounts c = t.stop();
  if (malloc_interposed()) {
    EXPECT_EQ(c.malloc_calls, 3u) << c;
    EXPECT_EQ(c.free_calls, 2u) << c;
  } else {  // ASan owns malloc (see alloc_interposer.cpp)
    EXPECT_EQ(c.malloc_calls, 0u) << c;
    EXPECT_EQ(c.free_calls, 0u) << c;
  }
  EXPECT_EQ(c.new_calls, 0u) << c;
}

TEST(AllocInterposer, CountsMutexLock) {
  std::mutex m;
  ScopedAllocationTracking t;
  m.lock();
  m.unlock();
  { const std::lock_guard<std::mutex> guard(m); }
  const bool got = m.try_lock();
  if (got) m.unlock();
  const AllocationCounts c = t.stop();
  EXPECT_TRUE(got);
  EXPECT_EQ(c.mutex_locks, 3u) << c;
  EXPECT_EQ(c.allocations(), 0u) << c;
}

TEST(AllocInterposer, NothingCountedWithTrackingOff) {
  start_tracking();
  const AllocationCounts before = stop_tracking();
  EXPECT_TRUE(before.clean()) << before;
  std::mutex m;
  int* p = new int(1);
  escape(p);
  delete p;
  void* q = std::malloc(16);
  escape(q);
  std::free(q);
  { const std::lock_guard<std::mutex> guard(m); }
  const AllocationCounts after = tracked_counts();
  EXPECT_TRUE(after.clean()) << after;
  EXPECT_FALSE(tracking());
}

TEST(AllocInterposer, OtherThreadsAreNotCounted) {
  std::atomic<int> phase{0};
  AllocationCounts worker_tracked;
  std::thread worker([&] {
    while (phase.load() != 1) std::this_thread::yield();
    // Untracked on this thread: allocations and a lock while the main thread tracks.
    std::mutex m;
    for (int i = 0; i < 100; ++i) {
      std::vector<int> v(static_cast<std::size_t>(i) + 1);
      escape(v.data());
      const std::lock_guard<std::mutex> guard(m);
    }
    // Now tracked on this thread: its own counters see its own work.
    start_tracking();
    std::string s(100, 'y');
    escape(s.data());
    worker_tracked = stop_tracking();
    phase.store(2);
  });
  AllocationCounts main_counts;
  {
    ScopedAllocationTracking t;
    phase.store(1);
    while (phase.load() != 2) std::this_thread::yield();
    main_counts = t.stop();
  }
  worker.join();
  EXPECT_TRUE(main_counts.clean()) << main_counts;
  EXPECT_GE(worker_tracked.new_calls, 1u) << worker_tracked;
}

TEST(AllocInterposer, KeepsTheFirstEventsBacktrace) {
  reset_first_event();
  {
    ScopedAllocationTracking t;
    int* p = new int(3);
    escape(p);
    delete p;
  }
  ASSERT_TRUE(has_first_event());
  reset_first_event();
  EXPECT_FALSE(has_first_event());
}

// Where assertions are on (dev, asan), ScopedAllocationTracking also makes Eigen abort on a heap
// allocation (EIGEN_RUNTIME_NO_MALLOC).
TEST(AllocInterposer, EigenHeapAllocationAbortsWhereAssertionsAreOn) {
#if defined(NDEBUG) || !defined(EIGEN_RUNTIME_NO_MALLOC)
  GTEST_SKIP() << "assertions off: Eigen's no-malloc check is compiled out";
#else
  EXPECT_DEATH(
      {
        ScopedAllocationTracking t;
        Eigen::VectorXd v(64);
        escape(v.data());
      },
      "heap allocation is forbidden");
#endif
}

// ---------------------------------------------------------------------------------------------
// The full stack, built as run_sim builds it.

// Tool poses at a configuration.
control::TaskTarget poses_at(const control::DualArmModel& model, const control::Vector15d& q) {
  control::KinematicsData kin;
  control::forward_kinematics(model, q, kin);
  control::TaskTarget t;
  t.X_BT = kin.X_BT;
  return t;
}

struct Stack {
  static constexpr double kJointLimitMarginRad = 45.0 * std::numbers::pi / 180.0;

  explicit Stack(const char* name)
      : model(control::sda10_params()),
        plant(make_plant()),
        robot(model, plant, model.q_home()),
        ring(std::make_unique<TelemetryRing>()),
        log_path(temp_csv(name)),
        logger(std::make_unique<firmware::TelemetryLogger>(*ring, log_path.string())),
        home(poses_at(model, model.q_home())),
        away(sim::default_target(model)),
        options(make_options(model, home)),
        core(std::make_unique<firmware::CycleCore>(model, robot, options.stale_cycles_max, ring.get())),
        cycle(std::make_unique<ControlCycle>(*core, options.control)) {
    if (!core->initialize()) throw std::runtime_error("no measurement");
    cycle->start();
    cycle->set_target(away);
  }
  ~Stack() {
    logger->stop();
    std::error_code ec;
    std::filesystem::remove(log_path, ec);
  }

  static hostsim::PlantParams make_plant() {
    hostsim::PlantParams p;
    p.noise_std_rad = 1e-5;  // dead time: the default kConfiguration law
    return p;
  }

  // Two walls: a ceiling over both tools and a side wall for the left tool, each placed so that
  // its potential zone (margin) takes in the default target but not home; a joint-limit margin of
  // 45 deg, which some joints cross on part of the way between the two poses (the closest, the
  // wrist bends, are 45.3 deg inside their limits at home). Gains 3/s (from 1.2) and a 60 mm position clamp (from 40) so that a
  // 1 s segment closes most of a 12 cm jump despite the plant's 100-150 ms dead time; a 30 deg/s
  // joint velocity limit (from 20) that still binds in the fast part of every move.
  static firmware::CycleOptions make_options(const control::DualArmModel& model, const control::TaskTarget& home) {
    firmware::CycleOptions o;
    o.control.period_s = make_plant().period_s;
    o.control.joint_limit_margin_rad = kJointLimitMarginRad;
    o.control.gain_rotation_1_s = 3.0;
    o.control.gain_position_1_s = 3.0;
    o.control.error_max_position_m = 0.06;
    o.control.joint_velocity_limit_rad_s = 30.0 * std::numbers::pi / 180.0;
    const control::Vector3d& pL = home.X_BT[0].p;
    control::VirtualWall ceiling;
    ceiling.c_B = control::Vector3d(0.0, 0.0, pL.z() + 0.115);
    ceiling.n_B = control::Vector3d::UnitZ();
    ceiling.margin_m = 0.03;
    control::VirtualWall side;
    side.c_B = control::Vector3d(0.0, pL.y() + 0.045, 0.0);
    side.n_B = control::Vector3d::UnitY();
    side.margin_m = 0.03;
    side.right = false;
    o.control.walls[0] = ceiling;
    o.control.walls[1] = side;
    o.control.num_walls = 2;
    if (auto e = control::validate(o.control, model)) throw std::invalid_argument(e->field + ": " + e->message);
    return o;
  }

  std::uint64_t stop_logger() {
    logger->stop();
    return logger->rows_written();
  }

  control::DualArmModel model;
  hostsim::PlantParams plant;
  hostsim::SimulatedRobot robot;
  std::unique_ptr<TelemetryRing> ring;
  std::filesystem::path log_path;
  std::unique_ptr<firmware::TelemetryLogger> logger;
  control::TaskTarget home;
  control::TaskTarget away;
  firmware::CycleOptions options;
  std::unique_ptr<firmware::CycleCore> core;
  std::unique_ptr<ControlCycle> cycle;
};

// Watches the run from the cycle thread (after each step): switches the target every
// `switch_cycles` until `switch_until` cycles, then holds home; counts what the controller did.
// Fixed-size state only: it runs under tracking.
struct Monitor {
  static constexpr int kMaxSegments = 64;

  Monitor(Stack& s, std::uint64_t switch_every, std::uint64_t switch_until_cycles)
      : stack(&s), switch_cycles(switch_every), switch_until(switch_until_cycles) {
    q_first = s.cycle->q_measured();
  }

  void after_cycle(const ControlCycle& cycle, const CycleResult& r) noexcept {
    const double err = std::max(r.pos_err_m[0], r.pos_err_m[1]);
    if (switching() && cycles_in_segment == 0 && segment < kMaxSegments) segment_start_err[segment] = err;
    ++cycles;
    ++cycles_in_segment;
    last = r;
    max_dq = std::max(max_dq, (cycle.q_measured() - q_first).cwiseAbs().maxCoeff());
    const control::TaskControlOutput& out = cycle.last_output();
    if (out.velocity_scale < 1.0) ++velocity_limited;
    if (out.position_limited) ++position_limited;
    if (out.wall_limited) ++wall_limited;
    // Saturation: some error component beyond its clamp.
    bool saturated = false;
    for (Arm arm : kArms) {
      const int row = control::task_row(arm);
      const auto& p = stack->options.control;
      saturated = saturated || out.error.segment<3>(row).cwiseAbs().maxCoeff() > p.error_max_rotation ||
                  out.error.segment<3>(row + 3).cwiseAbs().maxCoeff() > p.error_max_position_m;
    }
    if (saturated) ++saturated_cycles;
    // Potentials: joint-limit margin at the commanded configuration, walls at the measured tools.
    control::Vector15d grad;
    if (control::joint_limit_potential(stack->model, stack->options.control.joint_limit_margin_rad, cycle.q_cmd(),
                                       grad) > 0.0)
      ++joint_margin_cycles;
    bool in_wall_zone = false;
    for (int w = 0; w < stack->options.control.num_walls; ++w) {
      const control::VirtualWall& wall = stack->options.control.walls[static_cast<std::size_t>(w)];
      for (Arm arm : kArms) {
        if ((arm == Arm::kLeft && !wall.left) || (arm == Arm::kRight && !wall.right)) continue;
        const auto a = static_cast<std::size_t>(control::arm_index(arm));
        if ((cycle.kinematics().X_BT[a].p - wall.c_B).dot(wall.n_B) + wall.margin_m > 0.0) in_wall_zone = true;
      }
    }
    if (in_wall_zone) ++wall_zone_cycles;
    if (r.fault != firmware::CycleFault::kNone) ++fault_cycles;

    if (switch_cycles > 0 && cycles <= switch_until && cycles_in_segment == switch_cycles) {
      if (segment < kMaxSegments) segment_end_err[segment] = err;
      ++segment;
      cycles_in_segment = 0;
      away = cycles < switch_until && !away;  // after the last segment: home, for good
      stack->cycle->set_target(away ? stack->away : stack->home);
    }
  }

  bool switching() const noexcept { return switch_cycles > 0 && cycles < switch_until; }

  Stack* stack;
  std::uint64_t switch_cycles;
  std::uint64_t switch_until;
  control::Vector15d q_first;
  std::uint64_t cycles = 0, cycles_in_segment = 0;
  int segment = 0;
  bool away = true;
  CycleResult last{};
  double max_dq = 0.0;
  std::uint64_t velocity_limited = 0, position_limited = 0, wall_limited = 0, saturated_cycles = 0;
  std::uint64_t joint_margin_cycles = 0, wall_zone_cycles = 0, fault_cycles = 0;
  std::array<double, kMaxSegments> segment_start_err{};
  std::array<double, kMaxSegments> segment_end_err{};
};

// The run did real work: moved, saturated, hit the velocity limit, entered the joint-limit margin
// and the wall zones (in some cycles, not all), each 1 s segment closed most of its error, and
// after the last switch the tools converged on home within `dualarm sim`'s tolerance.
void expect_worked(const Monitor& m, std::uint64_t cycles) {
  EXPECT_EQ(m.cycles, cycles);
  EXPECT_EQ(m.fault_cycles, 0u);
  EXPECT_GT(m.max_dq, 0.1) << "the robot did not move";
  EXPECT_GT(m.saturated_cycles, 0u);
  EXPECT_LT(m.saturated_cycles, cycles);
  EXPECT_GT(m.velocity_limited, 0u);
  EXPECT_LT(m.velocity_limited, cycles);
  EXPECT_GT(m.joint_margin_cycles, 0u);
  EXPECT_LT(m.joint_margin_cycles, cycles);
  EXPECT_GT(m.wall_zone_cycles, 0u);
  EXPECT_LT(m.wall_zone_cycles, cycles);
  std::printf(
      "[ info     ] %llu cycles: max |q - q0| %.3f rad; saturated %llu, velocity-limited %llu, "
      "position-limited %llu, wall-limited %llu, in joint margin %llu, in wall zone %llu\n",
      static_cast<unsigned long long>(cycles), m.max_dq, static_cast<unsigned long long>(m.saturated_cycles),
      static_cast<unsigned long long>(m.velocity_limited), static_cast<unsigned long long>(m.position_limited),
      static_cast<unsigned long long>(m.wall_limited), static_cast<unsigned long long>(m.joint_margin_cycles),
      static_cast<unsigned long long>(m.wall_zone_cycles));
  const int segments = std::min(m.segment, Monitor::kMaxSegments);
  EXPECT_EQ(static_cast<std::uint64_t>(segments), m.switch_until / m.switch_cycles);
  for (int s = 0; s < segments; ++s) {
    const auto k = static_cast<std::size_t>(s);
    if (s < 2 || s == segments - 1)
      std::printf("[ info     ] segment %2d (%s): position error %6.1f mm -> %5.1f mm\n", s,
                  s % 2 == 0 ? "away" : "home", m.segment_start_err[k] * 1e3, m.segment_end_err[k] * 1e3);
    EXPECT_GT(m.segment_start_err[k], 0.08) << "segment " << s;  // the target really jumped
    EXPECT_LT(m.segment_end_err[k], 0.15 * m.segment_start_err[k]) << "segment " << s;
  }
  std::printf("[ info     ] final (home): position error L %.3f mm R %.3f mm, rotation error L %.4f R %.4f rad\n",
              m.last.pos_err_m[0] * 1e3, m.last.pos_err_m[1] * 1e3, m.last.rot_err_rad[0], m.last.rot_err_rad[1]);
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_LT(m.last.pos_err_m[a], 1e-3) << "arm " << a;
    EXPECT_LT(m.last.rot_err_rad[a], 0.01) << "arm " << a;
  }
}

constexpr std::uint64_t kWarmupCycles = 100;
constexpr std::uint64_t kSwitchingCycles = 10000;  // 20 segments of 1 s
constexpr std::uint64_t kSwitchCycles = 500;
constexpr std::uint64_t kSettleCycles = 1500;  // then 3 s on home
constexpr std::uint64_t kTrackedCycles = kSwitchingCycles + kSettleCycles;

firmware::LockstepRunOptions lockstep(const Stack& s, std::uint64_t cycles) {
  firmware::LockstepRunOptions o;
  o.period_s = s.plant.period_s;
  o.max_cycles = cycles;
  o.ring = s.ring.get();
  return o;
}

// Warm-up through run_lockstep outside tracking (first touches of every buffer and code path).
void warm_up(Stack& s) {
  const auto always = [&s](const CycleClock& clock) noexcept {
    (void)s.cycle->step(clock, false);
    return true;
  };
  ASSERT_EQ(firmware::run_lockstep(lockstep(s, kWarmupCycles), always), kWarmupCycles);
}

TEST(ZeroAlloc, LockstepRunnerCycle) {
  Stack s("lockstep");
  warm_up(s);
  Monitor m(s, kSwitchCycles, kSwitchingCycles);
  const auto keep_going = [&m, &s](const CycleClock& clock) noexcept {
    m.after_cycle(*s.cycle, s.cycle->step(clock, false));
    return true;
  };
  reset_first_event();
  std::uint64_t n = 0;
  AllocationCounts c;
  {
    ScopedAllocationTracking t;
    n = firmware::run_lockstep(lockstep(s, kTrackedCycles), keep_going);
    c = t.stop();
  }
  expect_clean(c, "run_lockstep");
  ASSERT_EQ(n, kTrackedCycles);
  expect_worked(m, kTrackedCycles);
  // Lockstep back-pressure: every row reached the file.
  const std::uint64_t rows = s.stop_logger();
  EXPECT_EQ(rows, kWarmupCycles + kTrackedCycles);
  EXPECT_EQ(s.cycle->telemetry_dropped(), 0u);
  EXPECT_EQ(count_lines(s.log_path), 1 + kWarmupCycles + kTrackedCycles);
}

// The harness catches an allocation or a lock on the cycle thread inside a runner: a step that
// builds a string and takes a mutex every 100 cycles is counted, with a backtrace.
TEST(ZeroAlloc, HarnessCatchesAnAllocatingStep) {
  Stack s("harness");
  warm_up(s);
  std::mutex m;
  std::uint64_t k = 0;
  const auto keep_going = [&](const CycleClock& clock) {
    (void)s.cycle->step(clock, false);
    if (++k % 100 == 0) {
      const std::lock_guard<std::mutex> guard(m);
      std::string text(100, 'x');
      escape(text.data());
    }
    return true;
  };
  reset_first_event();
  AllocationCounts c;
  {
    ScopedAllocationTracking t;
    static_cast<void>(firmware::run_lockstep(lockstep(s, 1000), keep_going));
    c = t.stop();
  }
  EXPECT_EQ(c.new_calls, 10u) << c;
  EXPECT_EQ(c.delete_calls, 10u) << c;
  EXPECT_EQ(c.mutex_locks, 10u) << c;
  EXPECT_TRUE(has_first_event());
}

TEST(ZeroAlloc, DirectStepCalls) {
  Stack s("direct");
  warm_up(s);
  Monitor m(s, kSwitchCycles, kSwitchingCycles);
  CycleClock clock;
  clock.period_us = s.plant.period_s * 1e6;
  reset_first_event();
  AllocationCounts c;
  {
    ScopedAllocationTracking t;
    for (std::uint64_t k = 0; k < kTrackedCycles; ++k) {
      // The lockstep runner's back-pressure, so that the logger keeps up and every row is written.
      while (s.ring->size() >= TelemetryRing::capacity()) std::this_thread::yield();
      clock.t_s = static_cast<double>(kWarmupCycles + k) * s.plant.period_s;
      const CycleResult r = s.cycle->step(clock, false);
      m.after_cycle(*s.cycle, r);
    }
    c = t.stop();
  }
  expect_clean(c, "ControlCycle::step");
  expect_worked(m, kTrackedCycles);
  const std::uint64_t rows = s.stop_logger();
  EXPECT_EQ(rows, kWarmupCycles + kTrackedCycles);
  EXPECT_EQ(count_lines(s.log_path), 1 + kWarmupCycles + kTrackedCycles);
}

TEST(ZeroAlloc, RealtimeRunnerCycle) {
  constexpr std::uint64_t kRealtimeCycles = 1000;  // 2 s at 500 Hz
  Stack s("realtime");
  warm_up(s);
  Monitor m(s, 0, 0);  // one target for the whole 2 s
  const auto keep_going = [&m, &s](const CycleClock& clock) noexcept {
    m.after_cycle(*s.cycle, s.cycle->step(clock, true));
    return true;
  };
  s.core->timing().reset();
  firmware::RealtimeRunOptions ro;
  ro.period_s = s.plant.period_s;
  ro.max_cycles = kRealtimeCycles;
  reset_first_event();
  std::uint64_t n = 0;
  AllocationCounts c;
  {
    ScopedAllocationTracking t;
    n = firmware::run_realtime(ro, s.core->timing(), keep_going);
    c = t.stop();
  }
  expect_clean(c, "run_realtime");
  ASSERT_EQ(n, kRealtimeCycles);
  EXPECT_EQ(m.fault_cycles, 0u);
  EXPECT_GT(m.max_dq, 0.1) << "the robot did not move";
  EXPECT_EQ(s.core->timing().wake.count(), kRealtimeCycles);
  EXPECT_EQ(s.core->timing().compute.count(), kRealtimeCycles);
  const std::uint64_t rows = s.stop_logger();
  EXPECT_GT(rows, kWarmupCycles);
  EXPECT_EQ(rows + s.cycle->telemetry_dropped(), kWarmupCycles + kRealtimeCycles);
  std::printf("[ info     ] realtime: max |q - q0| %.3f rad, deadline misses %llu, rows %llu, dropped %llu\n", m.max_dq,
              static_cast<unsigned long long>(s.core->timing().misses), static_cast<unsigned long long>(rows),
              static_cast<unsigned long long>(s.cycle->telemetry_dropped()));
}

// `dualarm jitter --payload cycle`.
TEST(ZeroAlloc, SimulatedCyclePayload) {
  std::unique_ptr<sim::CyclePayload> payload = sim::make_simulated_cycle_payload();
  for (int k = 0; k < 100; ++k) payload->run_once();
  constexpr int kCalls = 5000;
  reset_first_event();
  AllocationCounts c;
  const auto t0 = std::chrono::steady_clock::now();
  {
    ScopedAllocationTracking t;
    for (int k = 0; k < kCalls; ++k) payload->run_once();
    c = t.stop();
  }
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  expect_clean(c, "CyclePayload::run_once");
  // Not the idle stub: forward kinematics twice, an LDLT and an LLT of 12x12 take far more than
  // 0.2 us a cycle on any host.
  EXPECT_GT(elapsed_s, kCalls * 0.2e-6);
  std::printf("[ info     ] payload: %.2f us per run_once()\n", elapsed_s / kCalls * 1e6);
}

}  // namespace
}  // namespace dualarm::rt_test
