#include "rattle/tube_mpc/settings.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "rattle/model/config.h"
#include "rattle/model/limits.h"
#include "rattle/tube_mpc/box_qp.h"

namespace rattle {
namespace tube_mpc {

using model::ConfigNode;

const model::EnumNames<WorldForceLimit>& worldForceLimitNames() {
  static const model::EnumNames<WorldForceLimit> names{{"inscribed", WorldForceLimit::kInscribed},
                                                       {"body_box", WorldForceLimit::kBodyBox}};
  return names;
}

TubeMpcSettings TubeMpcSettings::load(const std::string& file) { return fromConfig(ConfigNode::loadFile(file)); }

TubeMpcSettings TubeMpcSettings::fromConfig(const ConfigNode& root) {
  TubeMpcSettings s;

  const ConfigNode c = root["controller"];
  s.dt_s = c.getPositive("dt");
  s.horizon_steps = c.getIntInRange("horizon_steps", 2, kMaxHorizon);
  s.wrench_rate_hz = c.getPositive("wrench_rate_hz");
  if (s.wrench_rate_hz * s.dt_s < 1.0) c.fail("wrench_rate_hz", "at least 1 / dt (one wrench per MPC step)");
  s.world_force_limit = c.getEnum("world_force_limit", worldForceLimitNames());

  const ConfigNode w = root["nominal_weights"];
  s.q_position = w.getNonNegative("position");
  s.q_velocity = w.getNonNegative("velocity");
  s.r_force = w.getPositive("force");
  s.p_position = w.getNonNegative("terminal_position");
  s.p_velocity = w.getNonNegative("terminal_velocity");

  const ConfigNode l = root["ancillary_lqr"];
  s.lqr_q_position = l.getPositive("position");
  s.lqr_q_velocity = l.getNonNegative("velocity");
  s.lqr_r_force = l.getPositive("force");

  const ConfigNode d = root["disturbance"];
  s.sigma_multiplier = d.getNonNegative("sigma_multiplier");
  s.min_mass_kg = d.getPositive("min_mass");
  s.force_floor_N = d.getPositiveVector("force_floor", 3);
  s.actuator_error_in_w = d.getBool("actuator_error");
  s.position_floor_m = d.getNonNegative("position_floor");
  s.velocity_floor_mps = d.getNonNegative("velocity_floor");
  static const model::EnumNames<bool> on_infeasible{{"reduce_coverage", true}, {"reject", false}};
  s.allow_reduced_coverage = d.getEnum("on_infeasible", on_infeasible);
  s.min_nominal_force_fraction = d.getNonNegative("min_nominal_force_fraction");
  if (s.min_nominal_force_fraction >= 1.0) d.fail("min_nominal_force_fraction", "a number in [0, 1)");

  const ConfigNode m = root["mrpi"];
  s.mrpi_epsilon = m.getPositive("epsilon");
  if (s.mrpi_epsilon >= 1.0) m.fail("epsilon", "a number in (0, 1) (relative to the size of W)");
  s.tube_min_update_period_s = m.getNonNegative("min_update_period");

  const ConfigNode q = root["qp"];
  s.qp_max_iterations = q.getIntInRange("max_iterations", 1, std::numeric_limits<int>::max());

  const ConfigNode a = root["attitude_control"];
  s.attitude_natural_frequency_radps = a.getPositive("natural_frequency");
  // The 62.5 Hz zero-order hold behaves as the continuous design only well below the command rate.
  if (s.attitude_natural_frequency_radps > 0.1 * s.wrench_rate_hz) {
    a.fail("natural_frequency", "a frequency in (0, 0.1 controller.wrench_rate_hz] rad/s",
           std::to_string(s.attitude_natural_frequency_radps));
  }
  s.attitude_damping_ratio = a.getPositive("damping_ratio");
  // Below 1/sqrt(2) the sensitivity |S(jw)| exceeds 1: the loop would amplify errors near wn.
  if (s.attitude_damping_ratio < std::sqrt(0.5) || s.attitude_damping_ratio > 2.0) {
    a.fail("damping_ratio", "a number in [1/sqrt(2), 2]", std::to_string(s.attitude_damping_ratio));
  }
  s.torque_norm_max_Nm = a.getPositive("torque_norm_max");

  const ConfigNode n = root["inputs"];
  s.odom_timeout_s = n.getPositive("odom_timeout");
  s.plan_fallback_to_global = n.getBool("fallback_to_global_plan");
  s.plan_alignment_max_delay_s = n.getNonNegative("plan_alignment_max_delay");
  s.plan_alignment_velocity_weight_s = n.getNonNegative("plan_alignment_velocity_weight");
  return s;
}

void TubeMpcSettings::applyScenario(const model::Scenario& scenario) {
  force_max_body_N = scenario.robot.planning_force_max;
  torque_max_body_Nm = scenario.robot.planning_torque_max;
  // The actuator's force error (1 + s_i)(1 + n_i) - 1 ~ s_i + n_i per body axis, at k sigma of the
  // largest axis: per world axis at that axis' limit (the error of a force along the axis; a body
  // error rotated across axes can reach |F| rather than F_max per axis, sqrt(3) more at a corner).
  const model::ActuatorUncertainty& a = scenario.actuator;
  const double sigma =
      std::sqrt(a.force_scale_sigma.cwiseAbs2().maxCoeff() + a.force_noise_fraction * a.force_noise_fraction);
  actuator_force_bound_N = actuator_error_in_w ? model::Vec3(sigma_multiplier * sigma * worldForceLimitForRobot())
                                               : model::Vec3::Zero();
  if (torque_norm_max_Nm < torque_max_body_Nm.norm()) {
    throw std::invalid_argument("tube MPC settings: attitude_control.torque_norm_max " + std::to_string(torque_norm_max_Nm) +
                                " N m is below |planning_torque_max| = " + std::to_string(torque_max_body_Nm.norm()) +
                                " N m of the robot file: it would cut torques the local planner may plan");
  }
}

model::Vec3 TubeMpcSettings::worldForceLimitForRobot() const { return worldForceLimit(*this, force_max_body_N); }

std::string TubeMpcSettings::summary() const {
  std::ostringstream os;
  os << "dt " << dt_s << " s, N " << horizon_steps << ", wrench " << wrench_rate_hz << " Hz, Q [" << q_position << ", "
     << q_velocity << "], R " << r_force << ", P [" << p_position << ", " << p_velocity << "], LQR [" << lqr_q_position
     << ", " << lqr_q_velocity << " | " << lqr_r_force << "], W at m +- " << sigma_multiplier << " sigma + floor "
     << force_floor_N.transpose() << " N + actuator " << actuator_force_bound_N.transpose() << " N, epsilon "
     << mrpi_epsilon << ", attitude wn " << attitude_natural_frequency_radps
     << " rad/s zeta " << attitude_damping_ratio << " cap " << torque_norm_max_Nm << " N m, force limit "
     << worldForceLimitNames().name(world_force_limit);
  return os.str();
}

model::Vec3 worldForceLimit(const TubeMpcSettings& s, const model::Vec3& f_max_body) {
  if (s.world_force_limit == WorldForceLimit::kBodyBox) return f_max_body;
  return model::inscribedWorldForceBox(f_max_body);
}

}  // namespace tube_mpc
}  // namespace rattle
