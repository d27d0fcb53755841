#pragma once
/// @file Object and contact physics for the squeeze grasp (paper Sec. V.B, Fig. 9, Appendix B):
/// a rigid object (optionally with a loose mass inside) held between two kinematically moved
/// compliant pads, resting on a compliant table until lifted. Behind the GraspPhysics interface
/// so that another engine can replace it. Models and parameters: docs/grasp-physics.md.
///
/// Frames (Drake monogram): B base/world (z up, gravity -z), O object, T tool = pad centre with
/// z_T the pad's outward normal (from the pad into the object). Wrenches are [torque; force].
///
/// The model (RigidObjectPhysics), per sub-step h (<= substep_s):
///  - Pad i (arm i) against the object's contact plane i (point c, unit outward normal n in B):
///    penetration d = (c - p_T) . n, in contact when 0 < d < max_penetration_m, the pad faces the
///    surface (z_T . (-n) > cos 60 deg) and its centre lies within contact_face_radius_m of c
///    (laterally). At the surface point q = p_T + d n, with v_rel the pad's velocity relative to
///    the object's material point there:
///      normal      F_n = max(0, s_k F(d) + c_n d_dot),  d_dot = -v_rel . n
///      tangential  bristle z (in the tangent plane): z += v_rel,t h;
///                  F_t = -(k_t z + c_t v_rel,t), |F_t| <= s_mu mu F_n (else the anchor slides:
///                  z = -F_t / k_t, slipping, slip_distance += |anchor displacement|)
///      torsion     angle phi: phi += w_rel . n h; M_n = -(k_t r^2/2 phi + c_t r^2/2 w_n),
///                  |M_n| <= (2/3) s_mu mu F_n r  (else phi slides, slipping)
///      tilt        M_tilt = s_k F'(d) r^2/4 (z_T x (-n)) - c_n r^2/4 w_rel,perp,
///                  |M_tilt| <= F_n r / 2
///    with F the object's stiffness curve, c_n its damping, mu its friction, r the pad radius, s_k
///    and s_mu the fault-injection scales. The pad receives [M_n n + M_tilt + (q - p_T) x F;
///    F = F_n n + F_t]; the object the opposite force at q and the opposite couple.
///  - Table z = z_table (set by reset()): each support point below it pushes up with
///    k_s pen - c_s v_z (>= 0) and has its own frictional bristle (mu_s); while touching, a
///    rolling-resistance torque -c_r w (times the fraction of points touching) damps rocking.
///  - Rigid body (container + fixed mass): semi-implicit Euler on momentum: v += a h, p += v h;
///    angular momentum about the COM L += tau h, w = R I^-1 R^T L (the gyroscopic term is implicit
///    in integrating L in B), q_BO = exp(w h) q_BO normalised.
///  - Sliding mass m_b on the line p + s a (in O): the 7 accelerations (a_cm, alpha, s_ddot) of
///    the coupled body-plus-particle are solved exactly each sub-step from the symmetric 7x7 mass
///    matrix (LDLT); the walls |s| > half_travel push back with k_w and the damping that gives the
///    requested restitution; each new wall contact counts as an impact.
///
/// Deterministic: the same inputs give bit-identical results. Not thread-safe.

#include <dualarm/config/grasp_settings.hpp>
#include <dualarm/config/object.hpp>
#include <dualarm/control/types.hpp>

#include <Eigen/Geometry>

#include <array>
#include <cstdint>

namespace dualarm::hostsim {

/// The state of one pad contact after the last step.
struct ContactState {
  bool in_contact = false;      ///< geometrically touching (0 < penetration < max)
  double penetration_m = 0.0;   ///< d [m]; 0 when open
  double normal_force_n = 0.0;  ///< F_n >= 0 [N] (object on pad, along the surface normal)
  control::Vector3d tangential_force_B = control::Vector3d::Zero();  ///< F_t on the pad, in B [N]
  double torsion_nm = 0.0;       ///< M_n on the pad about the surface normal n [N m]
  bool slipping = false;         ///< tangential or torsional friction at its limit
  double slip_distance_m = 0.0;  ///< accumulated sliding of pad vs surface since reset() [m]
};

/// An object-and-contact physics engine. One thread; step() on the simulation cycle.
class GraspPhysics {
 public:
  virtual ~GraspPhysics() = default;
  /// Places the object at rest at X_BO on its support (a table plane at the height implied by the
  /// support points), contacts open.
  virtual void reset(const control::Transform& X_BO) = 0;
  /// Advances by dt [s] with the pads moving kinematically (poses X_BT at the end of the step,
  /// velocities V_BT = [omega; v] in B). Internally sub-steps for stiffness.
  /// @note Real-time safe: no allocation, no locks, no throw.
  virtual void step(const std::array<control::Transform, 2>& X_BT, const std::array<control::Vector6d, 2>& V_BT,
                    double dt) noexcept = 0;
  /// Wrench exerted by the OBJECT ON pad i, about the pad centre, in B: [torque; force].
  virtual control::Vector6d wrench_on_pad_B(control::Arm arm) const noexcept = 0;
  virtual const ContactState& contact(control::Arm arm) const noexcept = 0;
  virtual control::Transform X_BO() const noexcept = 0;
  virtual control::Vector6d V_BO() const noexcept = 0;  ///< [omega; v_cm] in B
  virtual bool on_support() const noexcept = 0;         ///< resting on the table
  /// Fault injection: multiply friction (slip), stiffness (crush), add an external force on the
  /// object (pushed into the grasp).
  virtual void set_friction_scale(double s) noexcept = 0;
  virtual void set_stiffness_scale(double s) noexcept = 0;
  virtual void set_external_force_B(const control::Vector3d& f, const control::Vector3d& p_B) noexcept = 0;
};

/// Numerical and environment parameters of RigidObjectPhysics (the object's own are in
/// ObjectParams). Units in the names.
struct PhysicsParams {
  double substep_s = 0.25e-3;                                             ///< largest internal step [s]
  control::Vector3d gravity_B{0.0, 0.0, -config::kStandardGravity_m_s2};  ///< [m/s^2]
  double pad_tangential_stiffness_n_m = 3e4;                              ///< rubber pad shear stiffness k_t [N/m]
  double pad_tangential_damping_n_s_m = 60.0;                             ///< c_t [N s/m]
  double max_penetration_m = 0.05;                                        ///< deeper than this the pad is "through"
  double contact_face_radius_m = 0.12;            ///< lateral extent of each contact surface [m]
  bool support_enabled = true;                    ///< false: no table (free flight)
  double support_stiffness_n_m = 5e4;             ///< per support point [N/m]
  double support_damping_ratio = 0.7;             ///< of the vertical object-on-table mode
  double support_friction_mu = 0.5;               ///< object-table Coulomb coefficient
  double support_tangential_stiffness_n_m = 5e4;  ///< per support point [N/m]
  /// Rolling resistance on the table: a torque -c w on the body, scaled by the fraction of
  /// support points touching [N m s] (stops a ball or a box rocking on its support points).
  double support_rolling_damping_n_m_s = 0.05;
};

/// The built-in engine (model in the file comment).
class RigidObjectPhysics final : public GraspPhysics {
 public:
  /// Copies and validates the object; folds its fixed mass in (composite_inertia()). The object is
  /// reset() at the identity pose. @throws std::invalid_argument "<field>: <reason>" when
  /// validate(object) fails or the physics parameters are not positive/finite.
  explicit RigidObjectPhysics(const config::ObjectParams& object, const PhysicsParams& params = {});

  void reset(const control::Transform& X_BO) override;
  void step(const std::array<control::Transform, 2>& X_BT, const std::array<control::Vector6d, 2>& V_BT,
            double dt) noexcept override;
  control::Vector6d wrench_on_pad_B(control::Arm arm) const noexcept override;
  const ContactState& contact(control::Arm arm) const noexcept override;
  control::Transform X_BO() const noexcept override;
  control::Vector6d V_BO() const noexcept override;
  bool on_support() const noexcept override;
  void set_friction_scale(double s) noexcept override;
  void set_stiffness_scale(double s) noexcept override;
  /// The force [N] acts at the material point of the object that is at p_B [m] now (it moves with
  /// the object); f = 0 removes it.
  void set_external_force_B(const control::Vector3d& f, const control::Vector3d& p_B) noexcept override;

  // Beyond the interface: for tests, logs and scenario set-up.
  /// Sets pose and spatial velocity [omega; v_cm] in B, keeping the table and the contacts' memory.
  void set_state(const control::Transform& X_BO, const control::Vector6d& V_BO) noexcept;
  /// Kinetic plus gravitational potential energy (z = 0 reference) of body and sliding mass [J].
  [[nodiscard]] double mechanical_energy_j() const noexcept;
  /// Angular momentum of the rigid body about its COM, in B [N m s] (sliding mass excluded).
  [[nodiscard]] const control::Vector3d& angular_momentum_B() const noexcept { return L_B_; }
  /// Sliding-mass offset s from its travel centre [m] and its rate [m/s]; 0 without one.
  [[nodiscard]] double sliding_offset_m() const noexcept { return s_; }
  [[nodiscard]] double sliding_velocity_m_s() const noexcept { return s_dot_; }
  /// Number of wall impacts of the sliding mass since reset().
  [[nodiscard]] std::uint64_t wall_impacts() const noexcept { return wall_impacts_; }
  /// Height of the table plane [m].
  [[nodiscard]] double table_height_m() const noexcept { return table_z_; }
  /// The composite rigid body (container + fixed mass) and the total mass with the sliding mass.
  [[nodiscard]] const config::RigidBodyInertia& body() const noexcept { return body_; }
  [[nodiscard]] double total_mass_kg() const noexcept { return body_.mass_kg + m_b_; }
  [[nodiscard]] const config::ObjectParams& object() const noexcept { return object_; }
  [[nodiscard]] const PhysicsParams& params() const noexcept { return params_; }

 private:
  void substep(const std::array<control::Transform, 2>& X_BT, const std::array<control::Vector6d, 2>& V_BT,
               double h) noexcept;
  void pad_contact(int i, const control::Transform& X_BT, const control::Vector6d& V_BT,
                   const control::Vector3d& omega_B, double h, control::Vector3d& F_B,
                   control::Vector3d& tau_B) noexcept;
  void support_contacts(const control::Vector3d& omega_B, double h, control::Vector3d& F_B,
                        control::Vector3d& tau_B) noexcept;
  control::Vector3d omega_B() const noexcept;
  control::Matrix3d I_B() const noexcept;

  config::ObjectParams object_;
  PhysicsParams params_;
  config::RigidBodyInertia body_;
  control::Matrix3d I_inv_O_ = control::Matrix3d::Identity();
  double m_b_ = 0.0;        // sliding mass [kg] (0: none)
  double c_wall_ = 0.0;     // wall damping from restitution [N s/m]
  double c_support_ = 0.0;  // per support point [N s/m]

  // Body state: COM position and velocity, orientation, angular momentum about the COM (all B).
  control::Vector3d p_BCm_ = control::Vector3d::Zero();
  control::Vector3d v_BCm_ = control::Vector3d::Zero();
  Eigen::Quaterniond q_BO_ = Eigen::Quaterniond::Identity();
  control::Matrix3d R_BO_ = control::Matrix3d::Identity();
  control::Vector3d L_B_ = control::Vector3d::Zero();
  double s_ = 0.0, s_dot_ = 0.0;
  bool wall_contact_ = false;
  std::uint64_t wall_impacts_ = 0;

  // Contacts.
  std::array<ContactState, 2> contacts_{};
  std::array<control::Vector6d, 2> wrench_pad_B_{};
  std::array<control::Vector3d, 2> bristle_B_{};  // tangential bristle displacement [m]
  std::array<double, 2> torsion_angle_rad_{};
  std::array<control::Vector3d, config::kMaxSupportPoints> support_bristle_B_{};
  std::array<bool, config::kMaxSupportPoints> support_touching_{};
  double table_z_ = 0.0;

  // Pads at the end of the previous step (sub-steps interpolate from them).
  std::array<control::Transform, 2> X_BT_prev_{};
  bool have_prev_pads_ = false;

  double friction_scale_ = 1.0;
  double stiffness_scale_ = 1.0;
  control::Vector3d f_ext_B_ = control::Vector3d::Zero();
  control::Vector3d p_ext_O_ = control::Vector3d::Zero();
};

}  // namespace dualarm::hostsim
