#pragma once
/// \file
/// The in-process mission runner: the whole RATTLE loop (Simbody plant -> EKF -> global planner
/// with online replanning -> information-aware local planner -> tube MPC + attitude control ->
/// plant) in one process, in simulated time and in lock step, deterministic for a seed. It runs
/// the same cores and the same glue (glue.h) as the ROS nodes, at the nodes' rates: sensors,
/// estimator and wrench at the scenario's sensor rate, the estimate published at 10 Hz, the tube
/// MPC every dt, the local planner every T_l = N dt and at each new global plan, the global
/// planner after the start hold and at obstacle insertions that block its plan. Planning takes no
/// simulated time here (the nodes' plans arrive after their compute time).
#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rattle/model/scenario.h"

namespace rattle {
namespace mission {

struct RunnerOptions {
  std::string scenario_file;
  std::string config_dir;  ///< holds estimator.yaml, global_planner.yaml, local_planner.yaml, tube_mpc.yaml
  unsigned int seed{1};    ///< drives the simulator's noise and the global planner's sampler
  /// Replaces the scenario's information_weighting mode when set.
  std::optional<model::InformationWeighting::Mode> weighting;
  /// Replaces the scenario's fixed Gamma (used in mode fixed) when set.
  std::optional<model::Theta> fixed_gamma;
  /// Stop once the robot is in the goal region at rest (position and velocity tolerances).
  bool stop_at_goal{true};
  /// Mission time limit (s); <= 0: the scenario's duration.
  double duration_s{0.0};
  /// Local planner iteration budget only (wall-clock budget lifted) so that a run does not depend
  /// on the machine's load; false: the settings' wall-clock budget.
  bool deterministic_budget{true};
  /// When not empty: a CSV of the flight at the controller rate (true and reference states, tube
  /// nominal, applied and planned wrench) for plots and diagnosis.
  std::string trace_csv;
  /// Record RunSummary::geometry (the plans, the obstacles and the tube's z-axis set over time).
  bool record_geometry{false};
};

/// Processor time of one component of the loop over a run.
struct ComputeStats {
  long calls{0};
  double total_s{0.0};
  double max_s{0.0};
  void add(double s) {
    ++calls;
    total_s += s;
    if (s > max_s) max_s = s;
  }
};

/// What a figure of the flight needs (with RunnerOptions::record_geometry): positions in the world
/// frame, m; the tube's set Z of the z axis in its (position error, velocity error) plane.
struct RunGeometry {
  struct Path {
    double t_s{0.0};
    std::vector<model::Vec3> points;
  };
  struct TubeSet {
    double t_s{0.0};
    double mass_sigma_kg{0.0};
    std::vector<Eigen::Vector2d> vertices;  ///< [m, m/s]
  };
  struct Obstacle {
    double t_s{0.0};  ///< 0: from the start, else its insertion time
    model::Ellipsoid ellipsoid;
  };
  std::vector<Obstacle> obstacles;
  std::vector<Path> global_plans;  ///< each new global plan, from its start time
  std::vector<Path> local_plans;   ///< each local plan's nodes
  std::vector<TubeSet> tube_z;     ///< Z of the z axis each time the tube's model changed
};

/// One local plan as flown.
struct PlanRecord {
  double t_s{0.0};
  std::string status;
  std::array<double, 4> gamma{};
  std::array<double, 4> theta_hat{};           ///< the estimate the plan was made with
  std::array<double, 4> prior_variance{};      ///< the estimator's variance at t_s
  std::array<double, 4> predicted_variance{};  ///< diag((P^-1 + F)^-1) of the plan
  std::array<double, 4> achieved_variance{};   ///< the estimator's variance at the plan's end (or when replaced)
  /// diag((P^-1 + F_flown)^-1): the planner's information model (same estimate, same measurement
  /// model) evaluated on the motion as flown, the true states at the plan's nodes and the applied
  /// wrench averaged over each plan step. Predicted against flown separates what the plan promised
  /// from what the flight delivered; flown against achieved checks the information model itself.
  std::array<double, 4> flown_variance{};
  double achieved_at_s{0.0};
  bool complete{false};  ///< flown over its whole horizon (not replaced early, mission not ended)
  /// Plans overlap (node.replan_period < N dt): most are replaced before their horizon ends. Such a
  /// plan is closed at its replacement with the part flown, its first flown_steps steps:
  /// predicted_part_variance is the plan's own prediction over that part, diag((P^-1 + F_part)^-1)
  /// with the planner's information model on the planned states and inputs of those steps, to be
  /// compared with flown_variance and achieved_variance (over the same part). For a complete plan
  /// the part is the whole horizon.
  int flown_steps{0};
  std::array<double, 4> predicted_part_variance{};
  bool from_plan{false};  ///< started at the previous plan's state (node.replan_start: plan), not the estimate
  int iterations{0};
  double solve_time_s{0.0};
  double torque_correlation{0.0};  ///< Pearson correlation of applied and planned torque over the plan (all axes)
  /// Largest planned world force component over the plan relative to the world limit it was given
  /// (the tube's executable box): 1 = the plan uses all the tube can execute.
  double force_limit_ratio{0.0};
  /// Smallest clearance of the robot's sphere over the plan's nodes in the true world (m), and the
  /// nodes whose clearance the planner relaxed because the start state could not meet it.
  double plan_min_clearance_m{0.0};
  int relaxed_nodes{0};
  /// LocalPlan::terminal_brake_reserve_m (m; null in JSON when braking is off or there are no obstacles).
  double terminal_brake_reserve_m{0.0};
  bool fallback_solver{false};  ///< LocalPlan::fallback_solver
};

/// Per-run summary (the ROS demo's summary.json uses the same names, with runner "ros").
struct RunSummary {
  std::string scenario;
  unsigned int seed{0};
  std::string runner{"in_process"};
  std::string weighting;
  bool goal_reached{false};
  double time_to_goal_s{-1.0};  ///< < 0: never
  double final_position_error_m{0.0};
  double min_clearance_m{0.0};  ///< of the robot's sphere to any obstacle (true state)
  int collisions{0};            ///< entries into an obstacle
  bool left_bounds{false};
  int global_plans{0};
  int local_plans{0};
  int local_plans_from_plan{0};  ///< local plans started at the current plan's state (replan.h)
  std::map<std::string, int> local_plan_status;
  double fuel_Ns{0.0};             ///< integral of |F_applied| dt
  double torque_impulse_Nms{0.0};  ///< integral of |tau_applied| dt
  std::array<double, 4> truth{}, estimate{}, sigma{};
  std::array<double, 16> covariance{};  ///< the final estimate's 4x4 covariance, row-major
  double nees{0.0};
  std::array<double, 4> time_to_precision_s{};  ///< < 0: never (written as null)
  std::array<double, 4> gamma_on_s{};
  std::vector<PlanRecord> plans;
  // Beyond the fields: what a user checks next.
  double mission_time_s{0.0};
  double wall_time_s{0.0};
  double cpu_time_s{0.0};  ///< processor time of the run (independent of other load on the machine)
  double force_clip_fraction{0.0};   ///< fraction of wrench commands whose body force was clipped
  double torque_clip_fraction{0.0};
  double torque_correlation{0.0};    ///< applied vs planned torque over the local plans
  double attitude_error_rms_rad{0.0};  ///< against the reference while tracking local plans
  double max_z_extent_m{0.0};        ///< largest tube position extent used as planner margin
  double max_bound_excursion_m{0.0};  ///< furthest the robot's centre went outside the bounds (0: never)
  double max_bound_excursion_t_s{0.0};
  /// Processor time per component: estimator, tube_mpc (its steps), tube_mpc_update (new estimates),
  /// attitude_control (per sample), local_planner (its solves), global_planner (goals, replanning
  /// ticks and obstacle changes: the calls that plan), simulator.
  std::map<std::string, ComputeStats> compute;
  RunGeometry geometry;  ///< filled with RunnerOptions::record_geometry
};

/// Runs one mission. `progress` (may be empty) receives occasional one-line messages. Throws
/// model::ConfigError or std::runtime_error for bad input (scenario, settings).
RunSummary runMission(const RunnerOptions& options, const std::function<void(const std::string&)>& progress = {});

/// JSON text of a summary (one object), and of a list of summaries.
std::string toJson(const RunSummary& s, int indent = 0);
std::string toJson(const std::vector<RunSummary>& runs);
/// The geometry of a run as JSON: {"obstacles", "global_plans", "local_plans", "tube_z"}.
std::string geometryJson(const RunGeometry& g);

/// Writes text to path through a temporary name and a rename (nothing half-written).
void writeFileAtomically(const std::string& path, const std::string& text);

/// Parses "1-20", "3", "1,4,7" or "1-3,9" into seeds; throws std::invalid_argument with a message.
std::vector<unsigned int> parseSeeds(const std::string& text);
/// Parses none | covariance | fixed; throws std::invalid_argument.
model::InformationWeighting::Mode parseWeighting(const std::string& text);

}  // namespace mission
}  // namespace rattle
