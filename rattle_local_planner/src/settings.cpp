#include "rattle/local_planner/settings.h"

#include <sstream>

#include "rattle/model/config.h"
#include "rattle/model/limits.h"

namespace rattle {
namespace local_planner {

namespace {

using model::ConfigNode;

Eigen::VectorXd nonNegativeVector(const ConfigNode& n, const std::string& key, int size) {
  const Eigen::VectorXd v = n.getVector(key, size);
  if ((v.array() < 0.0).any()) n.fail(key, "a list of " + std::to_string(size) + " non-negative numbers");
  return v;
}

}  // namespace

const char* toString(WorldForceConstraint c) {
  switch (c) {
    case WorldForceConstraint::kNone:
      return "none";
    case WorldForceConstraint::kWorldBox:
      return "world_box";
    case WorldForceConstraint::kBall:
      return "ball";
  }
  return "unknown";
}

void LocalPlannerSettings::applyRobot(const model::RobotDescription& robot) {
  force_max_body = robot.planning_force_max;
  torque_max_body = torque_fraction * robot.planning_torque_max;
}

Vec3 LocalPlannerSettings::defaultForceMaxWorld() const { return model::inscribedWorldForceBox(force_max_body); }

LocalPlannerSettings LocalPlannerSettings::load(const std::string& file, const model::RobotDescription& robot) {
  const ConfigNode root = ConfigNode::loadFile(file);
  LocalPlannerSettings s;

  const ConfigNode hz = root["horizon"];
  s.horizon_steps = hz.getInt("steps");
  if (s.horizon_steps < 2 || s.horizon_steps > 400) hz.fail("steps", "an integer in [2, 400]");
  s.dt_s = hz.getPositive("dt");

  const ConfigNode w = root["weights"];
  s.weight_position = nonNegativeVector(w, "position", 3);
  s.weight_velocity = nonNegativeVector(w, "velocity", 3);
  s.weight_attitude = nonNegativeVector(w, "attitude", 4);
  s.weight_omega = nonNegativeVector(w, "omega", 3);
  s.weight_force = w.getPositiveVector("force", 3);
  s.weight_torque = w.getPositiveVector("torque", 3);
  s.terminal_scale = w.getNonNegative("terminal_scale");

  const ConfigNode l = root["limits"];
  for (const char* removed : {"force_max_body", "torque_max_body"}) {
    if (l.has(removed)) {
      l.fail(removed, "no such field: force and torque limits come from the robot file (limits.planning_force_max, "
                      "planning_torque_max); this file keeps only limits.torque_fraction and world_force_constraint");
    }
  }
  s.world_force_fraction = l.getPositive("world_force_fraction");
  if (s.world_force_fraction > 1.0) {
    l.fail("world_force_fraction", "a number in (0, 1]", std::to_string(s.world_force_fraction));
  }
  s.torque_fraction = l.getPositive("torque_fraction");
  if (s.torque_fraction > 1.0) l.fail("torque_fraction", "a number in (0, 1]", std::to_string(s.torque_fraction));
  const std::string wfc = l.getEnum("world_force_constraint", {"world_box", "ball", "none"});
  s.world_force_constraint = wfc == "world_box" ? WorldForceConstraint::kWorldBox
                             : wfc == "ball"    ? WorldForceConstraint::kBall
                                                : WorldForceConstraint::kNone;
  s.velocity_max_world = l.getPositiveVector("velocity_max_world", 3);
  s.omega_max_body = l.getPositiveVector("omega_max_body", 3);

  const ConfigNode o = root["obstacles"];
  s.inter_sample_margin = o.getBool("inter_sample_margin");
  s.obstacle_margin_m = o.getNonNegative("margin");
  s.support_epsilon_m = o.getPositive("support_epsilon");
  if (s.support_epsilon_m > 0.05) o.fail("support_epsilon", "a positive number <= 0.05 m");

  const ConfigNode inf = root["information"];
  s.fisher_variant = inf.getEnum("variant", {"prior_aware", "plain"}) == "plain" ? FisherVariant::kPlain
                                                                                 : FisherVariant::kPriorAware;
  s.plain_regularisation = inf.getPositiveVector("plain_regularisation", 4);
  const ConfigNode cw = inf["weighting"];
  s.weighting.alpha = cw.getPositive("alpha");
  s.weighting.beta = cw.getNonNegative("beta");
  s.weighting.variance_floor = cw.getPositiveVector("variance_floor", 4);
  s.weighting.gamma0 = nonNegativeVector(cw, "gamma0", 4);
  for (const char* moved : {"mode", "fixed_gamma"}) {
    if (cw.has(moved)) {
      cw.fail(moved, "no such field here: the weighting mode and a fixed Gamma are the scenario's "
                     "(information_weighting), see config/scenarios/README.md");
    }
  }

  const ConfigNode so = root["solver"];
  s.max_iterations = so.getInt("max_iterations");
  if (s.max_iterations < 1) so.fail("max_iterations", "a positive integer");
  s.tolerance = so.getPositive("tolerance");
  s.constraint_tolerance = so.getPositive("constraint_tolerance");
  s.wall_time_budget_s = so.getPositive("wall_time_budget");
  s.exact_hessian = so.getBool("exact_hessian");
  s.warm_start = so.getBool("warm_start");
  s.print_level = so.getInt("print_level");
  if (s.print_level < 0 || s.print_level > 12) so.fail("print_level", "an integer in [0, 12]");
  s.applyRobot(robot);
  return s;
}

void LocalPlannerSettings::applyScenario(const model::Scenario& scenario) {
  switch (scenario.information.mode) {
    case model::InformationWeighting::Mode::kNone:
      weighting.mode = CovarWeightSettings::Mode::kNone;
      break;
    case model::InformationWeighting::Mode::kCovariance:
      weighting.mode = CovarWeightSettings::Mode::kCovariance;
      break;
    case model::InformationWeighting::Mode::kFixed:
      weighting.mode = CovarWeightSettings::Mode::kFixed;
      break;
  }
  weighting.fixed_gamma = scenario.information.fixed_gamma;
}

std::string LocalPlannerSettings::summary() const {
  std::ostringstream o;
  o << "local planner: N=" << horizon_steps << " dt=" << dt_s << " s, |F|<=" << force_max_body.transpose()
    << " N (body), world force " << toString(world_force_constraint) << ", |tau|<=" << torque_max_body.transpose()
    << " N m, Fisher "
    << (fisher_variant == FisherVariant::kPriorAware ? "prior-aware" : "plain") << ", weighting "
    << (weighting.mode == CovarWeightSettings::Mode::kNone
            ? "none"
            : weighting.mode == CovarWeightSettings::Mode::kFixed ? "fixed" : "covariance")
    << ", Hessian " << (exact_hessian ? "exact" : "limited-memory") << ", budget " << wall_time_budget_s << " s";
  return o.str();
}

}  // namespace local_planner
}  // namespace rattle
