#include "rattle/local_planner/settings.h"

#include <limits>
#include <sstream>

#include "rattle/model/config.h"
#include "rattle/model/limits.h"

namespace rattle {
namespace local_planner {

using model::ConfigNode;

const model::EnumNames<WorldForceConstraint>& worldForceConstraintNames() {
  static const model::EnumNames<WorldForceConstraint> names{{"world_box", WorldForceConstraint::kWorldBox},
                                                            {"ball", WorldForceConstraint::kBall},
                                                            {"none", WorldForceConstraint::kNone}};
  return names;
}

const char* toString(WorldForceConstraint c) { return worldForceConstraintNames().name(c); }

const model::EnumNames<FisherVariant>& fisherVariantNames() {
  static const model::EnumNames<FisherVariant> names{{"prior_aware", FisherVariant::kPriorAware},
                                                     {"plain", FisherVariant::kPlain}};
  return names;
}

const model::EnumNames<BarrierStrategy>& barrierStrategyNames() {
  static const model::EnumNames<BarrierStrategy> names{{"monotone", BarrierStrategy::kMonotone},
                                                       {"adaptive", BarrierStrategy::kAdaptive}};
  return names;
}

const model::EnumNames<SolverMethod>& solverMethodNames() {
  static const model::EnumNames<SolverMethod> names{{"ipopt", SolverMethod::kIpopt},
                                                    {"structured", SolverMethod::kStructured}};
  return names;
}

void LocalPlannerSettings::applyRobot(const model::RobotDescription& robot) {
  force_max_body = robot.planning_force_max;
  torque_max_body = torque_fraction * robot.planning_torque_max;
  omega_max_body = Vec3::Constant(robot.max_angular_rate);
}

Vec3 LocalPlannerSettings::defaultForceMaxWorld() const { return model::inscribedWorldForceBox(force_max_body); }

LocalPlannerSettings LocalPlannerSettings::load(const std::string& file, const model::RobotDescription& robot) {
  return fromConfig(ConfigNode::loadFile(file), robot);
}

LocalPlannerSettings LocalPlannerSettings::fromConfig(const ConfigNode& root, const model::RobotDescription& robot) {
  LocalPlannerSettings s;

  const ConfigNode hz = root["horizon"];
  s.horizon_steps = hz.getIntInRange("steps", 2, 400);
  s.dt_s = hz.getPositive("dt");

  const ConfigNode w = root["weights"];
  s.weight_position = w.getNonNegativeVector("position", 3);
  s.weight_velocity = w.getNonNegativeVector("velocity", 3);
  s.weight_attitude = w.getNonNegativeVector("attitude", 4);
  s.weight_omega = w.getNonNegativeVector("omega", 3);
  s.weight_force = w.getPositiveVector("force", 3);
  s.weight_torque = w.getPositiveVector("torque", 3);
  s.terminal_scale = w.getNonNegative("terminal_scale");

  const ConfigNode l = root["limits"];
  for (const char* removed : {"force_max_body", "torque_max_body", "omega_max_body"}) {
    if (l.has(removed)) {
      l.fail(removed, "no such field: force, torque and angular-rate limits come from the robot file "
                      "(limits.planning_force_max, planning_torque_max, max_angular_rate); this file keeps only "
                      "limits.torque_fraction, world_force_fraction, world_force_constraint and velocity_max_world");
    }
  }
  s.world_force_fraction = l.getPositive("world_force_fraction");
  if (s.world_force_fraction > 1.0) {
    l.fail("world_force_fraction", "a number in (0, 1]", std::to_string(s.world_force_fraction));
  }
  s.torque_fraction = l.getPositive("torque_fraction");
  if (s.torque_fraction > 1.0) l.fail("torque_fraction", "a number in (0, 1]", std::to_string(s.torque_fraction));
  s.world_force_constraint = l.getEnum("world_force_constraint", worldForceConstraintNames());
  s.velocity_max_world = l.getPositiveVector("velocity_max_world", 3);
  if (s.velocity_max_world.maxCoeff() > robot.max_speed) {
    l.fail("velocity_max_world", "per-axis speeds at most the robot's limits.max_speed (" +
                                     std::to_string(robot.max_speed) + " m/s)");
  }

  const ConfigNode o = root["obstacles"];
  s.inter_sample_margin = o.getBool("inter_sample_margin");
  s.obstacle_margin_m = o.getNonNegative("margin");
  s.terminal_braking = o.getBool("terminal_braking");
  s.support_epsilon_m = o.getPositive("support_epsilon");
  if (s.support_epsilon_m > 0.05) o.fail("support_epsilon", "a positive number <= 0.05 m");

  const ConfigNode inf = root["information"];
  s.fisher_variant = inf.getEnum("variant", fisherVariantNames());
  s.plain_regularisation = inf.getPositiveVector("plain_regularisation", 4);
  const ConfigNode cw = inf["weighting"];
  s.weighting.alpha = cw.getPositive("alpha");
  s.weighting.beta = cw.getNonNegative("beta");
  s.weighting.variance_floor = cw.getPositiveVector("variance_floor", 4);
  s.weighting.gamma0 = cw.getNonNegativeVector("gamma0", 4);
  for (const char* moved : {"mode", "fixed_gamma"}) {
    if (cw.has(moved)) {
      cw.fail(moved, "no such field here: the weighting mode and a fixed Gamma are the scenario's "
                     "(information_weighting), see config/scenarios/README.md");
    }
  }

  const ConfigNode so = root["solver"];
  s.solver = so.getEnum("method", solverMethodNames());
  s.barrier = so.getEnum("barrier", barrierStrategyNames());
  s.max_iterations = so.getIntInRange("max_iterations", 1, std::numeric_limits<int>::max());
  s.tolerance = so.getPositive("tolerance");
  s.constraint_tolerance = so.getPositive("constraint_tolerance");
  s.wall_time_budget_s = so.getPositive("wall_time_budget");
  s.solver_threads = so.getIntInRange("threads", 1, 2);
  s.ipopt_fallback = so.getBool("ipopt_fallback");
  s.exact_hessian = so.getBool("exact_hessian");
  s.warm_start = so.getBool("warm_start");
  s.print_level = so.getIntInRange("print_level", 0, 12);
  s.applyRobot(robot);
  return s;
}

void LocalPlannerSettings::applyScenario(const model::Scenario& scenario) {
  applyRobot(scenario.robot);
  weighting.mode = scenario.information.mode;
  weighting.fixed_gamma = scenario.information.fixed_gamma;
}

std::string LocalPlannerSettings::summary() const {
  std::ostringstream o;
  o << "local planner: N=" << horizon_steps << " dt=" << dt_s << " s, |F|<=" << force_max_body.transpose()
    << " N (body), world force " << toString(world_force_constraint) << ", |tau|<=" << torque_max_body.transpose()
    << " N m, Fisher " << fisherVariantNames().name(fisher_variant) << ", weighting "
    << model::InformationWeighting::modeNames().name(weighting.mode)
    << ", solver " << solverMethodNames().name(solver)
    << (solver == SolverMethod::kStructured ? std::string(" (") + barrierStrategyNames().name(barrier) + " barrier, " +
                                                  std::to_string(solver_threads) +
                                                  (solver_threads == 1 ? " thread" : " threads") +
                                                  (ipopt_fallback ? ", Ipopt fallback)" : ")")
                                            : std::string())
    << ", Hessian " << (exact_hessian ? "exact" : "limited-memory") << ", budget " << wall_time_budget_s << " s";
  return o.str();
}

}  // namespace local_planner
}  // namespace rattle
