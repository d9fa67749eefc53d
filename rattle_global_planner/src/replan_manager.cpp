#include "rattle/global_planner/replan_manager.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rattle {
namespace global_planner {

const char* toString(ReplanEvent::Kind k) {
  switch (k) {
    case ReplanEvent::Kind::kNone:
      return "none";
    case ReplanEvent::Kind::kNewPlan:
      return "new plan";
    case ReplanEvent::Kind::kRejected:
      return "rejected";
    case ReplanEvent::Kind::kPlanFailed:
      return "plan failed";
  }
  return "unknown";
}

namespace {
double largestPrimitiveForce(const GlobalPlannerSettings& s) {
  double f = 0.0;
  for (const auto& p : s.primitive_forces_world) f = std::max(f, p.cwiseAbs().maxCoeff());
  return f;
}
}  // namespace

ReplanManager::ReplanManager(const GlobalPlannerSettings& settings, const model::World& world)
    : planner_(settings), time_budget_s_(settings.time_budget_s), mass_kg_(settings.default_mass_kg) {
  planner_.setWorld(world);
  primitive_force_N_ = largestPrimitiveForce(planner_.settings());
}

bool ReplanManager::setRobotState(const TransState& x, double stamp_s, std::string* why) {
  if (!x.allFinite() || !std::isfinite(stamp_s)) {
    if (why) *why = "robot state or stamp not finite";
    return false;
  }
  state_ = x;
  state_stamp_s_ = stamp_s;
  has_state_ = true;
  return true;
}

bool ReplanManager::setTimeBudget(double budget_s, std::string* why) {
  if (!std::isfinite(budget_s) || !(budget_s > 0.0)) {
    if (why) *why = "time budget " + std::to_string(budget_s) + " s is not positive";
    return false;
  }
  time_budget_s_ = budget_s;
  return true;
}

bool ReplanManager::setPrimitiveForce(double f, std::string* why) {
  if (!std::isfinite(f) || !(f > 0.0)) {
    if (why) *why = "primitive force " + std::to_string(f) + " N is not positive";
    return false;
  }
  primitive_force_N_ = f;
  return true;
}

bool ReplanManager::setMass(double m, std::string* why) {
  const auto& s = planner_.settings();
  if (!std::isfinite(m) || m < s.mass_min_kg || m > s.mass_max_kg) {
    if (why) {
      std::ostringstream os;
      os << "mass estimate " << m << " kg outside [" << s.mass_min_kg << ", " << s.mass_max_kg << "] kg";
      *why = os.str();
    }
    return false;
  }
  mass_kg_ = m;
  return true;
}

std::string ReplanManager::validateObstacles(const std::vector<model::Ellipsoid>& obstacles) {
  for (size_t i = 0; i < obstacles.size(); ++i) {
    const std::string r = obstacles[i].invalidReason();
    if (!r.empty()) return "obstacle " + std::to_string(i) + " ('" + obstacles[i].id + "'): " + r;
  }
  return "";
}

ReplanEvent ReplanManager::applyObstacles(const std::vector<model::Ellipsoid>& obstacles, double now_s) {
  model::World w = planner_.world();
  w.obstacles = obstacles;
  planner_.setWorld(w);
  ReplanEvent ev;
  ev.trigger = "obstacles";
  if (!has_goal_) return ev;
  if (hasPlan()) {
    const MotionCheck c = planner_.checkPlan(plan_, now_s - plan_start_s_);
    if (c == MotionCheck::kValid) return ev;
    return replan(now_s, "obstacles");
  }
  return pending_ ? replan(now_s, "obstacles") : ev;
}

ReplanEvent ReplanManager::setObstacles(const std::vector<model::Ellipsoid>& obstacles, double now_s) {
  const std::string bad = validateObstacles(obstacles);
  if (!bad.empty()) {
    ReplanEvent ev;
    ev.kind = ReplanEvent::Kind::kRejected;
    ev.trigger = "obstacles";
    ev.reason = bad;
    return ev;
  }
  return applyObstacles(obstacles, now_s);
}

ReplanEvent ReplanManager::insertObstacles(const std::vector<model::Ellipsoid>& add, double now_s) {
  const std::string bad = validateObstacles(add);
  if (!bad.empty()) {
    ReplanEvent ev;
    ev.kind = ReplanEvent::Kind::kRejected;
    ev.trigger = "obstacles";
    ev.reason = bad;
    return ev;
  }
  std::vector<model::Ellipsoid> all = planner_.world().obstacles;
  for (const auto& e : add) {
    bool replaced = false;
    for (auto& o : all) {
      if (!e.id.empty() && o.id == e.id) {
        o = e;
        replaced = true;
      }
    }
    if (!replaced) all.push_back(e);
  }
  return applyObstacles(all, now_s);
}

ReplanEvent ReplanManager::setGoal(const Vec3& g, double now_s) {
  const std::string bad = planner_.goalProblem(g);
  if (!bad.empty()) {
    ReplanEvent ev;
    ev.kind = ReplanEvent::Kind::kRejected;
    ev.trigger = "goal";
    ev.reason = bad;
    return ev;
  }
  goal_ = g;
  has_goal_ = true;
  return replan(now_s, "goal");
}

ReplanEvent ReplanManager::requestReplan(double now_s) {
  if (!has_goal_) {
    ReplanEvent ev;
    ev.kind = ReplanEvent::Kind::kRejected;
    ev.trigger = "service";
    ev.reason = "no goal yet";
    return ev;
  }
  return replan(now_s, "service");
}

ReplanEvent ReplanManager::tick(double now_s) {
  if (!pending_ || !has_goal_) return ReplanEvent{};
  return replan(now_s, "pending");
}

ReplanEvent ReplanManager::replan(double now_s, const std::string& trigger) {
  const auto& s = planner_.settings();
  ReplanEvent ev;
  ev.trigger = trigger;
  pending_ = true;
  const bool fresh = has_state_ && now_s - state_stamp_s_ <= s.state_timeout_s;
  const double t_sw = now_s + s.switch_over_delay_s;
  TransState x_sw;
  bool from_plan = false;
  if (hasPlan() && fresh) {
    const TransState x_plan_now = plan_.stateAt(now_s - plan_start_s_);
    from_plan = (x_plan_now.head<3>() - state_.head<3>()).norm() <= s.tracking_tolerance_m;
  }
  if (from_plan) {
    x_sw = plan_.stateAt(t_sw - plan_start_s_);
  } else if (fresh) {
    // Not tracking a plan (holding at the start): force-free prediction; a measured velocity just
    // outside the box (sensor noise) is clamped into it.
    x_sw = state_;
    x_sw.head<3>() += state_.tail<3>() * std::max(0.0, t_sw - state_stamp_s_);
    x_sw.tail<3>() = x_sw.tail<3>().cwiseMax(-s.velocity_max_world).cwiseMin(s.velocity_max_world);
  } else {
    ev.kind = ReplanEvent::Kind::kPlanFailed;
    ev.reason = has_state_ ? "robot state is stale" : "waiting for the robot state";
    return ev;
  }

  // Primitives for the limit the tube can execute now (rebuilding the problem only when it changed).
  const double f_now = largestPrimitiveForce(planner_.settings());
  if (std::abs(primitive_force_N_ - f_now) > 1e-9 * f_now) planner_.setPrimitiveForce(primitive_force_N_);
  PlanRequest req;
  req.start_world = x_sw;
  req.goal_position_world = goal_;
  req.mass_kg = mass_kg_;
  req.time_budget_s = time_budget_s_;
  req.algorithm = s.algorithm;
  req.seed = s.seed + plans_tried_++;
  req.record_tree = s.publish_tree;
  ev.result = planner_.plan(req);
  last_result_ = ev.result;
  if (!ev.result.exact()) {
    ev.kind = ReplanEvent::Kind::kPlanFailed;
    ev.reason = std::string(toString(ev.result.status)) + (ev.result.reason.empty() ? "" : ": " + ev.result.reason);
    // An invalid goal will not become valid by retrying; other failures are retried by tick().
    if (ev.result.status == PlanStatus::kInvalidGoal) pending_ = false;
    return ev;
  }
  pending_ = false;
  plan_ = ev.result.plan;
  plan_start_s_ = t_sw;
  ++plan_id_;
  ev.kind = ReplanEvent::Kind::kNewPlan;
  ev.plan_start_s = t_sw;
  std::ostringstream os;
  os << trigger << ": " << (from_plan ? "from the plan" : "from the robot state") << " at t_sw, "
     << plan_.rows.size() << " rows, " << plan_.duration() << " s, mass " << mass_kg_ << " kg, primitives "
     << primitive_force_N_ << " N, "
     << ev.result.solve_time_s * 1e3 << " ms";
  ev.reason = os.str();
  return ev;
}

}  // namespace global_planner
}  // namespace rattle
