#include <dualarm/firmware/mission_factory.hpp>

#include <dualarm/config/tag_layout.hpp>
#include <dualarm/firmware/locate_cycle.hpp>

#include <algorithm>
#include <stdexcept>

namespace dualarm::firmware {

using control::Arm;
using control::kArms;

GraspCycleOptions grasp_cycle_options(const GraspCycleOptions& base, const config::ObjectParams& object,
                                      const std::array<FtMount, control::kNumArms>& mounts,
                                      const config::GraspSettings& settings, double period_s, bool compensation) {
  if (!(period_s > 0.0)) throw std::invalid_argument("grasp options: the period must be > 0");
  GraspCycleOptions copt = base;
  copt.load_compensation = compensation;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(control::arm_index(arm));
    copt.X_FS[a] = mounts[a].X_FS;
    copt.tools[a] = mounts[a].tool;
  }
  copt.g_B = settings.g_B;
  copt.monitor.gravity_m_s2 = settings.g_B.norm();  // the monitors' inertial rules use the same gravity
  // The crush limit must sit above what the grasp itself asks: with load compensation the bottom
  // pad's set-point reaches eta_s + m g. Keep the monitor's limit (60 N by default) unless the
  // set-point and the object's data-sheet weight need more.
  const double weight_n = config::data_sheet_weight_n(object, settings.g_B);
  copt.monitor.crush_limit_n = std::max(copt.monitor.crush_limit_n, 2.0 * copt.squeeze.setpoint_n + 1.5 * weight_n);
  // A load loose inside the container shifts the support and hits the walls: the support rule
  // must tolerate its weight moving (its impacts are Fig. 22's spikes, not slips), and the
  // squeeze-loss rule a short unloading of one pad at an impact.
  if (object.sliding_mass) {
    const double ball_n = object.sliding_mass->mass_kg * settings.g_B.norm();
    copt.monitor.support_deficit_n = std::max(copt.monitor.support_deficit_n, ball_n);
    copt.monitor.balance_deficit_n = std::max(copt.monitor.balance_deficit_n, ball_n);  // slip (e): its own motion
    copt.monitor.slip_cycles = std::max(copt.monitor.slip_cycles, 6);
  }
  // Keep the squeeze loop's gain below the dead time's bound whatever the object's stiffness.
  copt.squeeze.gain_m_s_n = config::squeeze_gain_m_s_n(settings, object, copt.squeeze.setpoint_n,
                                                       copt.squeeze.gain_m_s_n);
  copt.cycle.control.period_s = period_s;
  copt.monitor.period_s = period_s;
  return copt;
}

namespace {

const control::TagLayout& default_layout_storage(const config::ObjectParams& object, Mission& m) {
  m.layout = config::default_tag_layout(object);
  return m.layout;
}

}  // namespace

Mission make_mission(const control::DualArmModel& model, const config::ObjectParams& object,
                     const control::TagLayout& layout, const MissionOptions& o, const MissionDevices& devices,
                     TelemetryRing* ring) {
  if (devices.robot == nullptr) throw std::invalid_argument("mission: no robot link");
  if (devices.ft == nullptr) throw std::invalid_argument("mission: no F/T source");
  Mission m;
  m.grasp = grasp_cycle_options(o.grasp, object, devices.ft_mounts, o.settings, o.period_s, o.compensation);
  m.grasp.cycle.stale_cycles_max = o.stale_cycles_max;
  m.grasp.approach_speed_m_s = std::max(m.grasp.approach_speed_m_s, o.approach_speed_min_m_s);
  // Home: the object centred in front of the robot, upright, lifted; the table under it.
  m.params = o.mission;
  const control::Transform X_default = default_placement(model, object);
  m.params.X_BO_home = X_default;
  m.params.X_BO_home.p.z() += m.params.lift_m;
  m.params.table_z_m = o.table_z_m.value_or(X_default.p.z());
  // An object whose pose is known needs no tags: without a layout it gets the default one (the
  // locate phase, which would read it, is skipped).
  const control::TagLayout& tags = layout.planes.empty() && o.mission.X_BO_known ? default_layout_storage(object, m)
                                                                                 : layout;
  m.servo_object = servo_object(model, object, tags);
  m.cycle = std::make_unique<MissionCycle>(model, *devices.robot, *devices.ft, tags, m.servo_object, o.servo, m.grasp,
                                           devices.cameras, m.params, ring, o.gate);
  return m;
}

}  // namespace dualarm::firmware
