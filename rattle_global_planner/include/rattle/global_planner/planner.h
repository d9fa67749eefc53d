#pragma once
/// \file
/// The global planner: a request (start state, goal, current mass estimate) in, a status and a
/// collision-free plan out. Expected outcomes are status values; nothing throws at run time.
#include <memory>
#include <string>
#include <vector>

#include "rattle/global_planner/collision.h"
#include "rattle/global_planner/plan.h"
#include "rattle/global_planner/settings.h"

namespace rattle {
namespace global_planner {

enum class PlanStatus {
  kExactSolution,        ///< the plan ends inside the goal region
  kApproximateSolution,  ///< budget spent; the plan ends at the node nearest the goal (see errors)
  kInvalidStart,         ///< start not finite, out of bounds, too fast or in collision
  kInvalidGoal,          ///< goal not finite, out of bounds or in collision
  kTimeout,              ///< budget spent without any progress (or approximate answers disabled)
  kInvalidRequest,       ///< bad mass or budget in the request
};
const char* toString(PlanStatus s);

struct PlanRequest {
  TransState start_world{TransState::Zero()};  ///< [r_world (m), v_world (m/s)]
  Vec3 goal_position_world{Vec3::Zero()};
  Vec3 goal_velocity_world{Vec3::Zero()};
  double mass_kg{9.583788668};  ///< current estimate; the plan is propagated with it
  Algorithm algorithm{Algorithm::kRattle};
  unsigned int seed{1};
  double time_budget_s{0.0};    ///< <= 0: the settings' budget
  bool record_tree{false};      ///< fill PlanResult::tree (rattle only)
};

struct TreeEdge {
  Vec3 from_world;
  Vec3 to_world;
};

struct PlanResult {
  PlanStatus status{PlanStatus::kTimeout};
  std::string reason;           ///< human-readable why, for the node's status
  Plan plan;                    ///< rows (empty unless exact or approximate)
  double position_error_m{0.0}; ///< |r_end - r_goal|
  double velocity_error_mps{0.0};
  double solve_time_s{0.0};     ///< wall clock of the whole request
  double first_solution_s{0.0}; ///< wall clock to the first exact solution
  size_t tree_nodes{0};
  size_t iterations{0};
  size_t improvements{0};       ///< better plans found by anytime improvement
  std::vector<TreeEdge> tree;

  bool exact() const { return status == PlanStatus::kExactSolution; }
};

/// Owns the OMPL problem (state/control spaces, propagator, validity, Bullet world).
/// Not thread-safe: one request at a time.
class GlobalPlanner {
 public:
  /// Throws std::invalid_argument when settings.primitive_forces_world is empty (set it with
  /// GlobalPlannerSettings::setPrimitiveForce from the derived limit, docs/limits.md).
  explicit GlobalPlanner(const GlobalPlannerSettings& settings);
  ~GlobalPlanner();

  /// Replaces the primitives by zero and +-force_N per world axis (rebuilds the problem).
  void setPrimitiveForce(double force_N);
  /// Sets bounds, obstacles and robot radius. Every obstacle must be valid() (validate input first).
  void setWorld(const model::World& world);
  const model::World& world() const { return world_; }
  const GlobalPlannerSettings& settings() const { return settings_; }
  const MotionChecker& checker() const { return checker_; }

  PlanResult plan(const PlanRequest& request);

  /// Re-checks every motion of `plan` from t_from_s (s from the plan start) to its end against the
  /// current world; the first invalid one decides. Rows beyond the end are not checked.
  MotionCheck checkPlan(const Plan& plan, double t_from_s = 0.0) const;

  /// Why the goal position is invalid in the current world ("" when valid).
  std::string goalProblem(const Vec3& goal_position_world) const;

 private:
  struct Ompl;
  GlobalPlannerSettings settings_;
  model::World world_;
  MotionChecker checker_;
  std::unique_ptr<Ompl> ompl_;
};

}  // namespace global_planner
}  // namespace rattle
