#pragma once
/// \file
/// Settings of the information-aware local planner, loaded once from config/local_planner.yaml.
#include <string>

#include "rattle/local_planner/solve_budget.h"
#include "rattle/model/config.h"
#include "rattle/model/scenario.h"
#include "rattle/model/types.h"

namespace rattle {
namespace local_planner {

using model::Theta;
using model::Vec3;
using model::Vec4;

/// Covariance-based information weighting (paper, figure "CovarWeight").
struct CovarWeightSettings {
  using Mode = model::InformationWeighting::Mode;  ///< the scenario's information_weighting.mode
  Mode mode{Mode::kCovariance};
  double alpha{2.2};  ///< tolerance factor above the floor (-)
  double beta{5.0};   ///< decay rate (-)
  /// sigma_n: floors on the *variances* of [m (kg^2), Ixx, Iyy, Izz ((kg m^2)^2)].
  Theta variance_floor{(Theta() << 0.03, 1e-4, 1e-4, 1e-4).finished()};
  Theta gamma0{(Theta() << 50.0, 20.0, 20.0, 20.0).finished()};       ///< Gamma_0
  Theta fixed_gamma{(Theta() << 50.0, 20.0, 20.0, 20.0).finished()};  ///< used in mode kFixed
};

/// Which information term enters the cost.
enum class FisherVariant {
  kPriorAware,  ///< Gamma^T diag((P^-1 + F)^-1): predicted posterior variances (default)
  kPlain,       ///< Gamma^T diag((F + diag(plain_regularisation))^-1): the paper's term, regularised
};

/// How the plan's force is kept inside what the tube MPC can execute, the per-world-axis box
/// PlanRequest::force_max_world (the tube's tightened limit), on top of the body box.
enum class WorldForceConstraint {
  kNone,      ///< body box only (comparison: the plan may ask more than the tube executes)
  kWorldBox,  ///< |(R(q_k) F_k)_i| <= force_max_world_i at each node's attitude (exact, 3 rows per stage)
  kBall,      ///< |F_k| <= min_i force_max_world_i (attitude-free, 1 row per stage, conservative)
};
const model::EnumNames<WorldForceConstraint>& worldForceConstraintNames();  ///< world_box, ball, none
const char* toString(WorldForceConstraint c);
const model::EnumNames<FisherVariant>& fisherVariantNames();  ///< prior_aware, plain

/// Which solver solves the planner's NLP.
enum class SolverMethod {
  kIpopt,       ///< Ipopt with MUMPS (general sparse LDL^T): the reference
  kStructured,  ///< the structured interior-point solver (structured_solver.h: Riccati + Fisher border)
};
const model::EnumNames<SolverMethod>& solverMethodNames();  ///< ipopt, structured

/// How the structured solver updates its barrier parameter (Ipopt always runs adaptive).
enum class BarrierStrategy {
  kMonotone,  ///< Fiacco-McCormick: mu decreased when its barrier problem is solved
  kAdaptive,  ///< Mehrotra's probing each iteration, monotone as the fallback (structured_solver.cpp)
};
const model::EnumNames<BarrierStrategy>& barrierStrategyNames();  ///< monotone, adaptive

struct LocalPlannerSettings {
  // Horizon
  int horizon_steps{40};  ///< N
  double dt_s{0.3};       ///< step (s); horizon N dt

  // Stage weights on the error against the global plan (diagonal Q), inputs (diagonal R).
  Vec3 weight_position{Vec3::Constant(10.0)};   ///< 1/m^2
  Vec3 weight_velocity{Vec3::Constant(5.0)};    ///< 1/(m/s)^2
  Vec4 weight_attitude{Vec4::Constant(1.0)};    ///< on q_world_body - q_ref (w, x, y, z)
  Vec3 weight_omega{Vec3::Constant(1.0)};       ///< 1/(rad/s)^2
  Vec3 weight_force{Vec3::Constant(1.0)};       ///< 1/N^2
  Vec3 weight_torque{Vec3::Constant(1.0)};      ///< 1/(N m)^2
  double terminal_scale{10.0};                  ///< Q_N = terminal_scale Q

  // Limits (box, per axis). The force and torque boxes come from the robot file (applyRobot):
  // force_max_body = robot planning_force_max, torque_max_body = torque_fraction * planning_torque_max.
  Vec3 force_max_body{model::RobotDescription().planning_force_max};    ///< N
  Vec3 torque_max_body{model::RobotDescription().planning_torque_max};  ///< N m
  double torque_fraction{1.0};  ///< share of the robot's planning torque the plan may use, (0, 1]
  /// Share of the tube's executable world force box the plan may use, (0, 1]: the rest lets the
  /// tube's nominal MPC steer back onto the plan (the tube's guarantee is about its nominal).
  double world_force_fraction{1.0};
  WorldForceConstraint world_force_constraint{WorldForceConstraint::kWorldBox};
  Vec3 velocity_max_world{Vec3::Constant(0.1)}; ///< m/s at the nodes (at most the robot's max_speed)
  Vec3 omega_max_body{Vec3::Constant(model::RobotDescription().max_angular_rate)};  ///< rad/s at the nodes: the robot's max_angular_rate

  // Obstacles
  bool inter_sample_margin{true};  ///< add the distance the robot can travel in dt/2 (see README)
  double obstacle_margin_m{0.0};   ///< extra clearance beyond the robot radius
  /// The last node must be able to stop an approach to an obstacle outside the clearance, braking
  /// as the start-aware margins assume (NlpProblem::terminal_brake_accel; README "Terminal braking").
  bool terminal_braking{true};
  double support_epsilon_m{1e-3};  ///< smoothing of the support function (conservative by at most this)

  // Information
  FisherVariant fisher_variant{FisherVariant::kPriorAware};
  Theta plain_regularisation{(Theta() << 0.01, 10.0, 10.0, 10.0).finished()};  ///< SI^-2, plain variant only
  CovarWeightSettings weighting;

  // Solver
  SolverMethod solver{SolverMethod::kIpopt};
  BarrierStrategy barrier{BarrierStrategy::kMonotone};  ///< structured solver only
  int max_iterations{400};
  double tolerance{1e-6};             ///< Ipopt tol (scaled NLP error)
  double constraint_tolerance{1e-6};  ///< Ipopt constr_viol_tol and the feasibility test of the best iterate
  double wall_time_budget_s{4.0};     ///< wall clock per solve (on budget_clock)
  /// The clock wall_time_budget_s is counted on: the wall (config) or, under a timing profile, the
  /// solving thread's CPU time (set by the node from its LoopTimer, not a config field).
  BudgetClock budget_clock{BudgetClock::kWall};
  /// Structured solver: 1, or 2 (a helper thread, fork_join.h, evaluates half of the stages'
  /// Jacobian and Hessian entries; the same iterates). Under a timing profile (budget_clock
  /// kThreadCpu) one thread: the profile emulates the computer from one thread's CPU time.
  int solver_threads{1};
  /// Structured solver: when it ends without a feasible iterate (kFailedNoFeasible), solve the same
  /// problem with Ipopt from the same start within what is left of the budget (LocalPlan::fallback_solver).
  bool ipopt_fallback{true};
  bool exact_hessian{true};           ///< false: Ipopt limited-memory quasi-Newton (comparison only)
  bool warm_start{true};              ///< shift the previous solution and multipliers
  int print_level{0};

  /// Loads and validates `file`, then applyRobot(robot); throws model::ConfigError naming the file
  /// and the field (a removed field such as limits.force_max_body is reported as such).
  static LocalPlannerSettings load(const std::string& file, const model::RobotDescription& robot);
  /// The same from an already parsed file (e.g. one a node patched with live-tuned values).
  static LocalPlannerSettings fromConfig(const model::ConfigNode& root, const model::RobotDescription& robot);
  /// Takes the force, torque and angular-rate limits from the robot description (the one source of limits).
  void applyRobot(const model::RobotDescription& robot);
  /// World force box the plan keeps when the request carries none (no tube status yet): the tube's
  /// untightened box for the body box, model::inscribedWorldForceBox(force_max_body).
  Vec3 defaultForceMaxWorld() const;
  /// The robot's and the mission's facts: applyRobot(scenario.robot), then the information
  /// weighting (mode, fixed Gamma) from the scenario's information_weighting block (a property of
  /// the mission, so it is written there only). Until called, the mode is covariance (CovarWeight).
  void applyScenario(const model::Scenario& scenario);
  /// One-paragraph human-readable summary.
  std::string summary() const;
};

}  // namespace local_planner
}  // namespace rattle
