/// @file Benchmarks of the per-cycle math: forward kinematics with the 12x15 Jacobian (against
/// orocos KDL as the anchor, built from the same model numbers), the damped least-squares step on
/// its own, and the whole control step as the 500 Hz cycle runs it. Figures: docs/performance.md.
///
/// Every benchmark cycles through precomputed, seeded random cases so that no branch or cache
/// effect of one fixed configuration is measured. Before any timing, main() checks that KDL and
/// dualarm agree (tool poses and Jacobian columns to 1e-9) and that every control case is what it
/// claims to be (status ok, walls far, position error saturated); it aborts with a message if not.

#include <dualarm/control/kinematics.hpp>
#include <dualarm/control/robot_model.hpp>
#include <dualarm/control/task_control.hpp>

#include <benchmark/benchmark.h>

#ifdef DUALARM_HAVE_KDL
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/joint.hpp>
#include <kdl/segment.hpp>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

namespace {

namespace dc = dualarm::control;

constexpr std::size_t kNumCases = 1024;  // power of two: the loops cycle with a mask
constexpr std::size_t kCaseMask = kNumCases - 1;
constexpr std::size_t kNumKinCases = 64;  // cases with stored kinematics (2 x 64 x ~3 KB stays in L2)
constexpr double kAgreeTol = 1e-9;

[[noreturn]] void fail(const char* what, std::size_t index, double value) {
  std::fprintf(stderr,
               "dualarm_bench: setup check failed: %s (case %zu, value %.3e); the "
               "benchmarks would compare different things, aborting\n",
               what, index, value);
  std::abort();
}

/// Two walls that apply to both tools and never bind: everything the SDA10 reaches lies within
/// ~1.4 m of the torso axis and above z = 0.2 m.
dc::TaskControlParams control_params() {
  dc::TaskControlParams p;
  p.num_walls = 2;
  p.walls[0].c_B = dc::Vector3d(2.5, 0.0, 0.0);  // far in front
  p.walls[0].n_B = dc::Vector3d::UnitX();
  p.walls[1].c_B = dc::Vector3d(0.0, 0.0, -1.0);  // far below
  p.walls[1].n_B = -dc::Vector3d::UnitZ();
  return p;
}

/// Seeded random cases, built once.
struct Cases {
  dc::DualArmModel model{dc::sda10_params()};
  dc::TaskControlParams params = control_params();
  std::vector<dc::Vector15d> q;             ///< uniform inside the position limits (FK benchmarks)
  std::vector<dc::Vector15d> q_meas;        ///< uniform inside the limits shrunk by the potential margin
  std::vector<dc::Vector15d> q_cmd;         ///< q_meas plus increments in flight (+-0.03 rad)
  std::vector<dc::TaskTarget> target;       ///< 0.1 rad and 5 cm (along one axis) from the tool poses
  std::vector<dc::KinematicsData> kin;      ///< at q_meas, first kNumKinCases cases
  std::vector<dc::KinematicsData> kin_cmd;  ///< at q_cmd, first kNumKinCases cases

  Cases() {
    std::mt19937_64 rng(20261213);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double margin = params.joint_limit_margin_rad;
    auto random_q = [&](double inset) {
      dc::Vector15d x;
      for (int i = 0; i < dc::kNumJoints; ++i) {
        const double lo = model.lower_rad()[i] + inset;
        const double hi = model.upper_rad()[i] - inset;
        x[i] = lo + (hi - lo) * unit(rng);
      }
      return x;
    };
    auto random_unit = [&]() {
      std::normal_distribution<double> n(0.0, 1.0);
      dc::Vector3d v(n(rng), n(rng), n(rng));
      return dc::Vector3d(v.normalized());
    };
    dc::KinematicsData k;
    for (std::size_t c = 0; c < kNumCases; ++c) {
      q.push_back(random_q(0.0));
      const dc::Vector15d qm = random_q(margin);
      dc::Vector15d qc = qm;
      for (int i = 0; i < dc::kNumJoints; ++i) qc[i] += 0.03 * (2.0 * unit(rng) - 1.0);
      qc = qc.cwiseMax(model.lower_rad()).cwiseMin(model.upper_rad());
      q_meas.push_back(qm);
      q_cmd.push_back(qc);
      dc::forward_kinematics(model, qm, k);
      dc::TaskTarget t;
      for (std::size_t a = 0; a < dc::kNumArms; ++a) {
        const auto axis = static_cast<int>(std::min(2.0, std::floor(3.0 * unit(rng))));
        const double sign = unit(rng) < 0.5 ? -1.0 : 1.0;
        t.X_BT[a].R = Eigen::AngleAxisd(0.1, random_unit()).toRotationMatrix() * k.X_BT[a].R;
        t.X_BT[a].p = k.X_BT[a].p + 0.05 * sign * dc::Vector3d::Unit(axis);
      }
      target.push_back(t);
      if (c < kNumKinCases) {
        kin.push_back(k);
        dc::forward_kinematics(model, qc, k);
        kin_cmd.push_back(k);
      }
    }
  }
};

const Cases& cases() {
  static const Cases c;
  return c;
}

// ---------------------------------------------------------------------------------------------
// FK + Jacobian

void BM_FkJacobian_dualarm(benchmark::State& state) {
  const Cases& cs = cases();
  auto kin = std::make_unique<dc::KinematicsData>();
  std::size_t i = 0;
  for (auto _ : state) {
    dc::forward_kinematics(cs.model, cs.q[i & kCaseMask], *kin);
    benchmark::DoNotOptimize(kin->J.data());
    benchmark::DoNotOptimize(kin->X_BT.data());
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_FkJacobian_dualarm);

#ifdef DUALARM_HAVE_KDL

KDL::Vector to_kdl(const dc::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

KDL::Frame to_kdl(const dc::Transform& X) {
  const dc::Matrix3d& R = X.R;
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                    to_kdl(X.p));
}

/// Torso + 7 joints of one arm, from the same numbers as DualArmModel: joint i rotates about the
/// axis h_B(i) through p_B(i), both in B at q = 0. KDL's RotAxis joint is Frame(Rot(h, q), p);
/// Segment's f_tip argument is the root-to-tip frame at q = 0, which is the identity here (KDL
/// stores pose(0)^-1 f_tip = Frame(-p)), so each segment is exactly the product-of-exponentials
/// factor exp(h^ q) about the line through p. A fixed last segment carries X_BF0 * X_FT, so the
/// chain's tip is the tool point.
KDL::Chain make_chain(const dc::DualArmModel& model, dc::Arm arm) {
  KDL::Chain chain;
  for (int j = 0; j < dc::kChainJoints; ++j) {
    const int i = dc::joint_index(arm, j);
    const KDL::Vector p = to_kdl(model.p_B(i));
    chain.addSegment(KDL::Segment(model.joint_name(i),
                                  KDL::Joint(model.joint_name(i), p, to_kdl(model.h_B(i)), KDL::Joint::RotAxis),
                                  KDL::Frame::Identity()));
  }
  chain.addSegment(KDL::Segment(std::string(dc::arm_name(arm)) + "_tool", KDL::Joint(KDL::Joint::None),
                                to_kdl(model.X_BF0(arm) * model.X_FT(arm))));
  return chain;
}

/// Both chains with their solvers and buffers, constructed once, outside any timed loop.
struct KdlArms {
  std::array<KDL::Chain, dc::kNumArms> chain;
  std::array<std::unique_ptr<KDL::ChainFkSolverPos_recursive>, dc::kNumArms> fk;
  std::array<std::unique_ptr<KDL::ChainJntToJacSolver>, dc::kNumArms> jac;
  std::array<KDL::JntArray, dc::kNumArms> q;
  std::array<KDL::Frame, dc::kNumArms> X_BT;
  std::array<KDL::Jacobian, dc::kNumArms> J;

  explicit KdlArms(const dc::DualArmModel& model) {
    for (dc::Arm arm : dc::kArms) {
      const auto a = static_cast<std::size_t>(dc::arm_index(arm));
      chain[a] = make_chain(model, arm);
      fk[a] = std::make_unique<KDL::ChainFkSolverPos_recursive>(chain[a]);
      jac[a] = std::make_unique<KDL::ChainJntToJacSolver>(chain[a]);
      q[a] = KDL::JntArray(chain[a].getNrOfJoints());
      J[a] = KDL::Jacobian(chain[a].getNrOfJoints());
    }
  }

  /// Tool poses and Jacobians (rows [v; omega], v at the tool point, in B) of both arms at q15.
  int compute(const dc::Vector15d& q15) {
    int status = 0;
    for (dc::Arm arm : dc::kArms) {
      const auto a = static_cast<std::size_t>(dc::arm_index(arm));
      for (int j = 0; j < dc::kChainJoints; ++j) q[a](static_cast<unsigned int>(j)) = q15[dc::joint_index(arm, j)];
      status |= fk[a]->JntToCart(q[a], X_BT[a]);
      status |= jac[a]->JntToJac(q[a], J[a]);
    }
    return status;
  }
};

/// KDL and dualarm must agree before their timings mean anything.
void check_kdl_agrees(const Cases& cs) {
  KdlArms kdl(cs.model);
  dc::KinematicsData kin;
  for (std::size_t c = 0; c < 16; ++c) {
    if (kdl.compute(cs.q[c]) != 0) fail("a KDL solver returned an error", c, 0.0);
    dc::forward_kinematics(cs.model, cs.q[c], kin);
    for (dc::Arm arm : dc::kArms) {
      const auto a = static_cast<std::size_t>(dc::arm_index(arm));
      const int row = dc::task_row(arm);
      double err = 0.0;
      for (unsigned int r = 0; r < 3; ++r) {
        const auto ri = static_cast<int>(r);
        err = std::max(err, std::abs(kdl.X_BT[a].p(r) - kin.X_BT[a].p[ri]));
        for (unsigned int k = 0; k < 3; ++k)
          err = std::max(err, std::abs(kdl.X_BT[a].M(r, k) - kin.X_BT[a].R(ri, static_cast<int>(k))));
      }
      if (!(err <= kAgreeTol)) fail("KDL and dualarm tool poses differ", c, err);
      err = 0.0;
      for (int j = 0; j < dc::kChainJoints; ++j) {
        const int col = dc::joint_index(arm, j);
        const auto jj = static_cast<unsigned int>(j);
        for (unsigned int r = 0; r < 3; ++r) {
          const auto ri = static_cast<int>(r);
          err = std::max(err, std::abs(kdl.J[a](r, jj) - kin.J(row + 3 + ri, col)));  // v
          err = std::max(err, std::abs(kdl.J[a](r + 3, jj) - kin.J(row + ri, col)));  // omega
        }
      }
      if (!(err <= kAgreeTol)) fail("KDL and dualarm Jacobian columns differ", c, err);
    }
  }
}

void BM_FkJacobian_KDL(benchmark::State& state) {
  const Cases& cs = cases();
  KdlArms kdl(cs.model);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(kdl.compute(cs.q[i & kCaseMask]));
    benchmark::DoNotOptimize(kdl.J[0].data.data());
    benchmark::DoNotOptimize(kdl.J[1].data.data());
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_FkJacobian_KDL);

#endif  // DUALARM_HAVE_KDL

// ---------------------------------------------------------------------------------------------
// Control

/// Every control case must be ok, its walls must not bind, and its position error must saturate.
void check_control_cases(const Cases& cs) {
  dc::TaskSpaceController ctrl(cs.model, cs.params);
  dc::KinematicsData kin;
  dc::KinematicsData kin_cmd;
  dc::TaskControlOutput out;
  for (std::size_t c = 0; c < kNumCases; ++c) {
    dc::forward_kinematics(cs.model, cs.q_meas[c], kin);
    dc::forward_kinematics(cs.model, cs.q_cmd[c], kin_cmd);
    const dc::Status s = ctrl.step(kin, cs.q_cmd[c], kin_cmd, cs.target[c], out);
    if (s != dc::Status::kOk) fail("TaskSpaceController::step() did not return ok", c, 0.0);
    if (out.wall_limited) fail("a wall removed part of dq", c, 0.0);
    for (int w = 0; w < cs.params.num_walls; ++w) {
      const dc::VirtualWall& wall = cs.params.walls[static_cast<std::size_t>(w)];
      for (const dc::Transform& X : kin_cmd.X_BT) {
        const double s_w = (X.p - wall.c_B).dot(wall.n_B) + wall.margin_m;
        if (s_w > 0.0) fail("a wall potential is active", c, s_w);
      }
    }
    const double e_pos = std::max(out.error.segment<3>(3).cwiseAbs().maxCoeff(),
                                  out.error.segment<3>(9).cwiseAbs().maxCoeff());
    if (!(e_pos > cs.params.error_max_position_m)) fail("the position error does not saturate", c, e_pos);
  }
}

/// The whole per-cycle step: FK at the measured and at the commanded configuration, then step().
void BM_ControlStep_full(benchmark::State& state) {
  const Cases& cs = cases();
  dc::TaskSpaceController ctrl(cs.model, cs.params);
  auto kin = std::make_unique<dc::KinematicsData>();
  auto kin_cmd = std::make_unique<dc::KinematicsData>();
  dc::TaskControlOutput out;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t c = i & kCaseMask;
    dc::forward_kinematics(cs.model, cs.q_meas[c], *kin);
    dc::forward_kinematics(cs.model, cs.q_cmd[c], *kin_cmd);
    benchmark::DoNotOptimize(ctrl.step(*kin, cs.q_cmd[c], *kin_cmd, cs.target[c], out));
    benchmark::DoNotOptimize(out.dq_rad.data());
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_ControlStep_full);

/// The same step in closed loop, as on the robot: q follows its own increments (no dead time), so
/// consecutive cycles are close and the warm-started inverse iteration starts near its answer.
/// Every 256 cycles (about 0.5 s) it jumps to the next random case and target.
void BM_ControlStep_closed_loop(benchmark::State& state) {
  const Cases& cs = cases();
  dc::TaskSpaceController ctrl(cs.model, cs.params);
  auto kin = std::make_unique<dc::KinematicsData>();
  auto kin_cmd = std::make_unique<dc::KinematicsData>();
  dc::TaskControlOutput out;
  dc::Vector15d q = cs.q_meas[0];
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t c = (i >> 8) & kCaseMask;
    if ((i & 255) == 0) q = cs.q_meas[c];
    dc::forward_kinematics(cs.model, q, *kin);
    dc::forward_kinematics(cs.model, q, *kin_cmd);
    benchmark::DoNotOptimize(ctrl.step(*kin, q, *kin_cmd, cs.target[c], out));
    q += out.dq_rad;
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_ControlStep_closed_loop);

/// step() alone (errors, V, the inverse iteration, two factorizations, limits, walls) on stored
/// kinematics; the difference to BM_ControlStep_full is the two forward_kinematics() calls.
void BM_DLS_only(benchmark::State& state) {
  const Cases& cs = cases();
  dc::TaskSpaceController ctrl(cs.model, cs.params);
  dc::TaskControlOutput out;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t c = i % kNumKinCases;
    benchmark::DoNotOptimize(ctrl.step(cs.kin[c], cs.q_cmd[c], cs.kin_cmd[c], cs.target[c], out));
    benchmark::DoNotOptimize(out.dq_rad.data());
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_DLS_only);

// ---------------------------------------------------------------------------------------------
// Prototypes for control/ (measured here only; control/ is unchanged). They time the
// Gram matrix A = J_a J_a^T of step() (a GEMM call in the callgrind profile, docs/performance.md)
// three ways, on the same 64 stored Jacobians. J (not J_a) is used: V is block-diagonal on the
// rows, so J_a has the same sparsity and the same cost.

/// As in step(): Eigen routes a 12x15 * 15x12 fixed-size product through its blocked GEMM kernel
/// (rows + cols + depth = 39 > EIGEN_GEMM_TO_COEFFBASED_THRESHOLD = 20), with packing.
void BM_Gram_current(benchmark::State& state) {
  const Cases& cs = cases();
  dc::Matrix12d A;
  std::size_t i = 0;
  for (auto _ : state) {
    const dc::Matrix12x15d& J = cs.kin[i % kNumKinCases].J;
    A.noalias() = J * J.transpose();
    benchmark::DoNotOptimize(A.data());
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_Gram_current);

/// Coefficient-based (unrolled, vectorized) fixed-size product: no GEMM blocking, no packing.
void BM_Gram_lazy(benchmark::State& state) {
  const Cases& cs = cases();
  dc::Matrix12d A;
  std::size_t i = 0;
  for (auto _ : state) {
    const dc::Matrix12x15d& J = cs.kin[i % kNumKinCases].J;
    A.noalias() = J.lazyProduct(J.transpose());
    benchmark::DoNotOptimize(A.data());
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_Gram_lazy);

/// The dual-arm structure: arm rows are zero in the other arm's columns, so A = [A_LL A_LR; A_RL
/// A_RR] with A_aa = J_a8 J_a8^T (6x8 per chain: torso + 7 joints) and A_LR = j_L0 j_R0^T (the
/// torso columns only, rank one).
void gram_blocks(const dc::Matrix12x15d& J, dc::Matrix12d& A) noexcept {
  using Matrix6x8d = Eigen::Matrix<double, 6, 8>;
  Matrix6x8d JL = J.block<6, 8>(0, 0);
  Matrix6x8d JR;
  JR.col(0) = J.block<6, 1>(6, 0);
  JR.rightCols<7>() = J.block<6, 7>(6, 8);
  A.topLeftCorner<6, 6>().noalias() = JL.lazyProduct(JL.transpose());
  A.bottomRightCorner<6, 6>().noalias() = JR.lazyProduct(JR.transpose());
  A.topRightCorner<6, 6>().noalias() = JL.col(0) * JR.col(0).transpose();
  A.bottomLeftCorner<6, 6>() = A.topRightCorner<6, 6>().transpose();
}

void BM_Gram_blocks(benchmark::State& state) {
  const Cases& cs = cases();
  dc::Matrix12d A;
  std::size_t i = 0;
  for (auto _ : state) {
    gram_blocks(cs.kin[i % kNumKinCases].J, A);
    benchmark::DoNotOptimize(A.data());
    benchmark::ClobberMemory();
    ++i;
  }
}
BENCHMARK(BM_Gram_blocks);

/// The prototypes must compute the same A as step() does.
void check_prototypes(const Cases& cs) {
  dc::Matrix12d A_ref;
  dc::Matrix12d A;
  for (std::size_t c = 0; c < kNumKinCases; ++c) {
    const dc::Matrix12x15d& J = cs.kin[c].J;
    A_ref.noalias() = J * J.transpose();
    A.noalias() = J.lazyProduct(J.transpose());
    const double e_lazy = (A - A_ref).cwiseAbs().maxCoeff();
    if (!(e_lazy <= 1e-12)) fail("lazyProduct Gram matrix differs", c, e_lazy);
    gram_blocks(J, A);
    const double e_blocks = (A - A_ref).cwiseAbs().maxCoeff();
    if (!(e_blocks <= 1e-12)) fail("block Gram matrix differs", c, e_blocks);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Cases& cs = cases();
#ifdef DUALARM_HAVE_KDL
  check_kdl_agrees(cs);
  std::fprintf(stderr, "dualarm_bench: KDL and dualarm agree to %.0e (16 random q, both arms)\n", kAgreeTol);
#else
  std::fprintf(stderr, "dualarm_bench: built without orocos KDL; BM_FkJacobian_KDL is absent\n");
#endif
  check_control_cases(cs);
  check_prototypes(cs);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
