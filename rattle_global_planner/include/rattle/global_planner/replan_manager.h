#pragma once
/// \file
/// Online replanning rules of the global planner, ROS-free (the node only converts messages):
/// - a new plan is computed when the goal changes, when an obstacle update intersects the part of the
///   current plan not yet flown, on request (service), and while a goal waits for its first plan;
/// - it starts from the robot's predicted state at the switch-over time t_sw = now + delay: the current
///   plan's state at t_sw while the robot tracks it (within tracking_tolerance), else the latest robot
///   state propagated force-free to t_sw;
/// - the latest accepted mass estimate is used at every (re)plan;
/// - bad input (goal outside the bounds or in an obstacle, degenerate ellipsoids, NaN states, masses
///   outside the accepted range) is rejected with a reason and the previous plan stays in force.
/// Times are absolute seconds on the caller's clock (ROS time in the node). Not thread-safe.
#include <string>
#include <vector>

#include "rattle/global_planner/planner.h"

namespace rattle {
namespace global_planner {

struct ReplanEvent {
  enum class Kind {
    kNone,        ///< nothing to do
    kNewPlan,     ///< `result.plan` replaces the current plan from `plan_start_s`
    kRejected,    ///< the input was rejected (reason); nothing changed
    kPlanFailed,  ///< a (re)plan was needed but produced no exact plan (reason, result.status)
  };
  Kind kind{Kind::kNone};
  std::string trigger;  ///< "goal", "obstacles", "service", "pending"
  std::string reason;
  PlanResult result;
  double plan_start_s{0.0};
};
const char* toString(ReplanEvent::Kind k);

class ReplanManager {
 public:
  ReplanManager(const GlobalPlannerSettings& settings, const model::World& world);

  /// Latest robot state [r_world, v_world] measured at stamp_s. Rejects non-finite values.
  bool setRobotState(const TransState& x_world, double stamp_s, std::string* why);
  /// Mass estimate (kg) for the next plans. Rejects non-finite or out-of-range values.
  bool setMass(double mass_kg, std::string* why);

  /// Primitive force magnitude (N) for the next plans, derived by the caller with
  /// model::primitiveForceMagnitude from the tube's executable limit (docs/limits.md); applied at
  /// the next (re)plan. Rejects non-positive or non-finite values.
  bool setPrimitiveForce(double force_N, std::string* why);
  /// Wall-clock budget (s) of the next plans (initially the settings' time_budget; live tuning).
  /// Rejects non-positive or non-finite values.
  bool setTimeBudget(double budget_s, std::string* why);
  double timeBudget() const { return time_budget_s_; }
  /// Magnitude the next plan will use (N).
  double primitiveForce() const { return primitive_force_N_; }

  /// Replaces the whole obstacle set; replans when the unflown plan now collides.
  ReplanEvent setObstacles(const std::vector<model::Ellipsoid>& obstacles, double now_s);
  /// Adds obstacles (an existing id is replaced); replans when the unflown plan now collides.
  ReplanEvent insertObstacles(const std::vector<model::Ellipsoid>& obstacles, double now_s);
  /// New goal position (zero goal velocity); replans.
  ReplanEvent setGoal(const Vec3& goal_world, double now_s);
  /// Replans now towards the current goal (service call).
  ReplanEvent requestReplan(double now_s);
  /// Periodic: plans for a goal still waiting for its first plan (e.g. no robot state before).
  ReplanEvent tick(double now_s);

  bool hasPlan() const { return !plan_.empty(); }
  const Plan& plan() const { return plan_; }
  double planStart() const { return plan_start_s_; }
  unsigned int planId() const { return plan_id_; }
  bool hasGoal() const { return has_goal_; }
  const Vec3& goal() const { return goal_; }
  double mass() const { return mass_kg_; }
  bool pending() const { return pending_; }
  const GlobalPlanner& planner() const { return planner_; }
  const PlanResult& lastResult() const { return last_result_; }

 private:
  ReplanEvent replan(double now_s, const std::string& trigger);
  ReplanEvent applyObstacles(const std::vector<model::Ellipsoid>& obstacles, double now_s);
  static std::string validateObstacles(const std::vector<model::Ellipsoid>& obstacles);

  GlobalPlanner planner_;
  double primitive_force_N_{0.0};
  double time_budget_s_{0.0};
  Plan plan_;
  double plan_start_s_{0.0};
  unsigned int plan_id_{0};
  unsigned int plans_tried_{0};
  bool has_goal_{false};
  Vec3 goal_{Vec3::Zero()};
  bool has_state_{false};
  TransState state_{TransState::Zero()};
  double state_stamp_s_{0.0};
  double mass_kg_;
  bool pending_{false};
  PlanResult last_result_;
};

}  // namespace global_planner
}  // namespace rattle
