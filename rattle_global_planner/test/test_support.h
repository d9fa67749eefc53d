#pragma once
// Helpers shared by the global planner's tests: scenario loading and an independent dense re-check
// of a plan with the exact clearance of rattle_model (no Bullet, no certification logic).
#include <cmath>
#include <string>
#include <vector>

#include "rattle/global_planner/planner.h"
#include "rattle/model/limits.h"
#include "rattle/model/scenario.h"

namespace rattle {
namespace global_planner {
namespace testing {

inline std::string sourcePath(const std::string& rel) { return std::string(RATTLE_SOURCE_DIR) + "/" + rel; }

/// The shipped settings with primitives derived from the shipped robot as when no tube status
/// exists: the fraction of the tube's untightened world box, mass converged.
inline GlobalPlannerSettings defaultSettings() {
  GlobalPlannerSettings s = GlobalPlannerSettings::load(sourcePath("config/global_planner.yaml"));
  const model::RobotDescription robot = model::RobotDescription::load(sourcePath("config/astrobee.yaml"));
  s.setPrimitiveForce(model::primitiveForceMagnitude(model::inscribedWorldForceBox(robot.planning_force_max),
                                                     robot.params.mass, 0.0, 0.0, s.primitive_force_fraction));
  return s;
}

struct Problem {
  std::string name;  ///< the scenario's
  model::World world;
  PlanRequest request;
  double goal_velocity_tolerance{0.0};
};

/// World (with every timed insertion present when asked) and the start/goal request of a scenario.
inline Problem scenarioProblem(const std::string& rel_file, bool with_insertions) {
  const model::Scenario sc = model::Scenario::load(sourcePath(rel_file));
  Problem p;
  p.name = sc.name;
  p.world = sc.world;
  if (with_insertions) {
    for (const auto& i : sc.insertions) p.world.obstacles.push_back(i.obstacle);
  }
  p.request.start_world << sc.start.position_world, Vec3::Zero();
  p.request.goal_position_world = sc.goal.pose.position_world;
  p.request.mass_kg = sc.robot.params.mass;
  return p;
}

/// Result of re-checking a plan at a spatial resolution.
struct DenseCheck {
  double min_clearance_m{INFINITY};  ///< exact sphere clearance, minimum over the samples
  bool in_bounds{true};
  bool velocity_ok{true};
  double max_reproduction_error{0.0};  ///< |row state - state propagated from row 0 with the inputs|
  size_t samples{0};
};

/// Samples every row's motion so that consecutive samples are at most `resolution_m` apart
/// (|v| max over a row times the sub-step), and propagates the inputs from the first row.
inline DenseCheck denseCheck(const Plan& plan, const model::World& world, const Vec3& v_max,
                             double resolution_m = 1e-3) {
  DenseCheck out;
  if (plan.rows.empty()) return out;
  TransState x;
  x << plan.rows[0].r_world, plan.rows[0].v_world;
  for (size_t i = 0; i < plan.rows.size(); ++i) {
    const PlanRow& r = plan.rows[i];
    TransState xr;
    xr << r.r_world, r.v_world;
    out.max_reproduction_error = std::max(out.max_reproduction_error, (xr - x).cwiseAbs().maxCoeff());
    if (i + 1 == plan.rows.size()) break;
    const double T = plan.rows[i + 1].t_s - r.t_s;
    const Vec3 a = r.F_world / plan.mass_kg;
    const double v_bar = std::max(r.v_world.norm(), (r.v_world + a * T).norm());
    const int n = std::max(1, static_cast<int>(std::ceil(v_bar * T / resolution_m)));
    for (int k = 0; k <= n; ++k) {
      const double t = T * k / n;
      const Vec3 p = r.r_world + r.v_world * t + 0.5 * a * t * t;
      const Vec3 v = r.v_world + a * t;
      out.min_clearance_m = std::min(out.min_clearance_m, world.clearance(p));
      out.in_bounds = out.in_bounds && world.bounds.contains(p);
      out.velocity_ok = out.velocity_ok && (v.cwiseAbs().array() <= v_max.array() + 1e-12).all();
      ++out.samples;
    }
    x = propagateDoubleIntegrator(x, r.F_world, plan.mass_kg, T);
  }
  return out;
}

/// A point of `plan` after t_from_s + 5 s, in the open space between wall_1 (y = -8.5) and the goal
/// (y in [-8.2, -8.0]), where a small blocker leaves a way round; falls back to 60 % of what is left.
inline Vec3 blockerPoint(const Plan& plan, double t_from_s) {
  std::vector<Vec3> cand;
  for (double t = t_from_s + 5.0; t <= plan.duration(); t += 0.5) {
    const Vec3 p = plan.stateAt(t).head<3>();
    if (p.y() >= -8.2 && p.y() <= -8.0) cand.push_back(p);
  }
  if (!cand.empty()) return cand[cand.size() / 2];
  return plan.stateAt(t_from_s + 0.6 * (plan.duration() - t_from_s)).head<3>();
}

}  // namespace testing
}  // namespace global_planner
}  // namespace rattle
