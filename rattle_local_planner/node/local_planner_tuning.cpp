#include "local_planner_tuning.h"

namespace rattle {
namespace local_planner_node {

using local_planner::CovarWeightSettings;
using local_planner::LocalPlannerSettings;

NodeSettings NodeSettings::fromConfig(const model::ConfigNode& root, double horizon_s) {
  const model::ConfigNode n = root["node"];
  NodeSettings s;
  const mission::ReplanSettings replan = mission::ReplanSettings::fromConfig(root, horizon_s);
  s.replan_period_s = replan.period_s;
  s.replan_start = replan.start;
  s.replan_start_max_lag_s = replan.start_max_lag_s;
  s.max_state_age_s = n.getPositive("max_state_age");
  s.tube_status_timeout_s = n.getPositive("tube_status_timeout");
  return s;
}

namespace {
/// `over` merged into `base` (a deep copy): maps key by key, anything else replaced.
YAML::Node merged(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = out[key] ? merged(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}
}  // namespace

Tuning::Tuning(const std::string& file, const model::Scenario& scenario, const std::string& override_yaml)
    : file_(file), scenario_(scenario) {
  model::ConfigNode root = model::ConfigNode::loadFile(file);
  if (!override_yaml.empty()) {
    YAML::Node over;
    try {
      over = YAML::Load(override_yaml);
    } catch (const YAML::Exception& e) {
      throw model::ConfigError(file, "~settings_override", "a YAML map", e.what());
    }
    if (!over.IsMap()) throw model::ConfigError(file, "~settings_override", "a YAML map", override_yaml);
    file_ = file + " (with ~settings_override " + override_yaml + ")";
    root = model::ConfigNode(merged(root.raw(), over), file_);
  }
  root_ = root.raw();
  current_.planner = LocalPlannerSettings::fromConfig(root, scenario.robot);
  current_.planner.applyScenario(scenario);
  current_.node = NodeSettings::fromConfig(root, current_.planner.horizon_steps * current_.planner.dt_s);
}

namespace {

int modeIndex(CovarWeightSettings::Mode m) {
  switch (m) {
    case CovarWeightSettings::Mode::kNone:
      return rattle::LocalPlanner_none;
    case CovarWeightSettings::Mode::kCovariance:
      return rattle::LocalPlanner_covariance;
    case CovarWeightSettings::Mode::kFixed:
      return rattle::LocalPlanner_fixed;
  }
  return rattle::LocalPlanner_covariance;
}

YAML::Node seq(std::initializer_list<double> v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double x : v) n.push_back(x);
  return n;
}

}  // namespace

rattle::LocalPlannerConfig Tuning::toConfig() const {
  const LocalPlannerSettings& s = current_.planner;
  rattle::LocalPlannerConfig c;
  c.weighting_mode = modeIndex(s.weighting.mode);
  c.alpha = s.weighting.alpha;
  c.beta = s.weighting.beta;
  c.gamma0_m = s.weighting.gamma0(0);
  c.gamma0_ixx = s.weighting.gamma0(1);
  c.gamma0_iyy = s.weighting.gamma0(2);
  c.gamma0_izz = s.weighting.gamma0(3);
  c.variance_floor_m = s.weighting.variance_floor(0);
  c.variance_floor_ixx = s.weighting.variance_floor(1);
  c.variance_floor_iyy = s.weighting.variance_floor(2);
  c.variance_floor_izz = s.weighting.variance_floor(3);
  c.weight_position_x = s.weight_position(0);
  c.weight_position_y = s.weight_position(1);
  c.weight_position_z = s.weight_position(2);
  c.weight_velocity_x = s.weight_velocity(0);
  c.weight_velocity_y = s.weight_velocity(1);
  c.weight_velocity_z = s.weight_velocity(2);
  c.weight_attitude_w = s.weight_attitude(0);
  c.weight_attitude_x = s.weight_attitude(1);
  c.weight_attitude_y = s.weight_attitude(2);
  c.weight_attitude_z = s.weight_attitude(3);
  c.weight_omega_x = s.weight_omega(0);
  c.weight_omega_y = s.weight_omega(1);
  c.weight_omega_z = s.weight_omega(2);
  c.terminal_scale = s.terminal_scale;
  c.weight_force_x = s.weight_force(0);
  c.weight_force_y = s.weight_force(1);
  c.weight_force_z = s.weight_force(2);
  c.weight_torque_x = s.weight_torque(0);
  c.weight_torque_y = s.weight_torque(1);
  c.weight_torque_z = s.weight_torque(2);
  c.replan_period = current_.node.replan_period_s;
  return c;
}

bool Tuning::apply(const rattle::LocalPlannerConfig& c, TunedSettings* out, std::string* why) {
  YAML::Node y = YAML::Clone(root_);
  y["weights"]["position"] = seq({c.weight_position_x, c.weight_position_y, c.weight_position_z});
  y["weights"]["velocity"] = seq({c.weight_velocity_x, c.weight_velocity_y, c.weight_velocity_z});
  y["weights"]["attitude"] = seq({c.weight_attitude_w, c.weight_attitude_x, c.weight_attitude_y, c.weight_attitude_z});
  y["weights"]["omega"] = seq({c.weight_omega_x, c.weight_omega_y, c.weight_omega_z});
  y["weights"]["force"] = seq({c.weight_force_x, c.weight_force_y, c.weight_force_z});
  y["weights"]["torque"] = seq({c.weight_torque_x, c.weight_torque_y, c.weight_torque_z});
  y["weights"]["terminal_scale"] = c.terminal_scale;
  YAML::Node w = y["information"]["weighting"];
  w["alpha"] = c.alpha;
  w["beta"] = c.beta;
  w["gamma0"] = seq({c.gamma0_m, c.gamma0_ixx, c.gamma0_iyy, c.gamma0_izz});
  w["variance_floor"] = seq({c.variance_floor_m, c.variance_floor_ixx, c.variance_floor_iyy, c.variance_floor_izz});
  y["node"]["replan_period"] = c.replan_period;
  TunedSettings t;
  try {
    const model::ConfigNode root(y, "live tuning of " + file_);
    t.planner = LocalPlannerSettings::fromConfig(root, scenario_.robot);
    t.node = NodeSettings::fromConfig(root, t.planner.horizon_steps * t.planner.dt_s);
  } catch (const std::exception& e) {
    *why = e.what();
    return false;
  }
  // The mode is the scenario's until tuned; the fixed Gamma stays the scenario's.
  t.planner.weighting.fixed_gamma = current_.planner.weighting.fixed_gamma;
  switch (c.weighting_mode) {
    case rattle::LocalPlanner_none:
      t.planner.weighting.mode = CovarWeightSettings::Mode::kNone;
      break;
    case rattle::LocalPlanner_covariance:
      t.planner.weighting.mode = CovarWeightSettings::Mode::kCovariance;
      break;
    case rattle::LocalPlanner_fixed:
      t.planner.weighting.mode = CovarWeightSettings::Mode::kFixed;
      break;
    default:
      *why = "weighting_mode " + std::to_string(c.weighting_mode) + " is not none (0), covariance (1) or fixed (2)";
      return false;
  }
  current_ = t;
  *out = t;
  return true;
}

}  // namespace local_planner_node
}  // namespace rattle
