#include "rattle/global_planner/planner.h"

#include <stdexcept>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SimpleDirectedControlSampler.h>
#include <ompl/control/planners/est/EST.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/pdst/PDST.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/util/Console.h>

#include "rattle/global_planner/ompl_problem.h"
#include "rattle/global_planner/rattle_rrt.h"

namespace rattle {
namespace global_planner {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Projection on the position, for the cell-based planners (KPIECE1, PDST).
class PositionProjection : public ob::ProjectionEvaluator {
 public:
  PositionProjection(const ob::StateSpace* space, double cell_m) : ob::ProjectionEvaluator(space) {
    cellSizes_ = std::vector<double>(3, cell_m);
  }
  unsigned int getDimension() const override { return 3; }
  void project(const ob::State* state, Eigen::Ref<Eigen::VectorXd> projection) const override {
    const double* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
    projection << v[0], v[1], v[2];
  }
};

}  // namespace

const char* toString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kExactSolution:
      return "exact solution";
    case PlanStatus::kApproximateSolution:
      return "approximate solution";
    case PlanStatus::kInvalidStart:
      return "invalid start";
    case PlanStatus::kInvalidGoal:
      return "invalid goal";
    case PlanStatus::kTimeout:
      return "timeout";
    case PlanStatus::kInvalidRequest:
      return "invalid request";
  }
  return "unknown";
}

struct GlobalPlanner::Ompl {
  std::shared_ptr<ob::RealVectorStateSpace> space;
  std::shared_ptr<oc::RealVectorControlSpace> cspace;
  oc::SpaceInformationPtr si;
  std::shared_ptr<DoubleIntegratorPropagator> prop;
};

GlobalPlanner::GlobalPlanner(const GlobalPlannerSettings& settings) : settings_(settings) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  if (settings_.primitive_forces_world.empty()) {
    throw std::invalid_argument(
        "global planner: no primitive forces; derive them with model::primitiveForceMagnitude and "
        "GlobalPlannerSettings::setPrimitiveForce");
  }
  setWorld(world_);
}

GlobalPlanner::~GlobalPlanner() = default;

void GlobalPlanner::setPrimitiveForce(double force_N) {
  settings_.setPrimitiveForce(force_N);
  setWorld(world_);
}

void GlobalPlanner::setWorld(const model::World& world) {
  world_ = world;
  MotionChecker::Limits lim;
  lim.bounds = world.bounds;
  lim.velocity_max_world = settings_.velocity_max_world;
  lim.clearance_margin_m = settings_.clearance_margin_m;
  lim.certification_resolution_m = settings_.certification_resolution_m;
  lim.bullet_tolerance_m = settings_.bullet_tolerance_m;
  checker_.setLimits(lim);
  checker_.setObstacles(world.obstacles, world.robot_radius);

  auto o = std::make_unique<Ompl>();
  o->space = std::make_shared<ob::RealVectorStateSpace>(6);
  ob::RealVectorBounds b(6);
  for (int i = 0; i < 3; ++i) {
    b.setLow(static_cast<unsigned>(i), world.bounds.min(i));
    b.setHigh(static_cast<unsigned>(i), world.bounds.max(i));
    b.setLow(static_cast<unsigned>(i + 3), -settings_.velocity_max_world(i));
    b.setHigh(static_cast<unsigned>(i + 3), settings_.velocity_max_world(i));
  }
  o->space->setBounds(b);
  o->space->registerDefaultProjection(std::make_shared<PositionProjection>(o->space.get(), 0.1));
  o->cspace = std::make_shared<oc::RealVectorControlSpace>(o->space, 3);
  double f_max = 1e-9;
  for (const auto& f : settings_.primitive_forces_world) f_max = std::max(f_max, f.cwiseAbs().maxCoeff());
  ob::RealVectorBounds cb(3);
  cb.setLow(-f_max);
  cb.setHigh(f_max);
  o->cspace->setBounds(cb);
  const std::vector<Vec3> prims = settings_.primitive_forces_world;
  o->cspace->setControlSamplerAllocator(
      [prims](const oc::ControlSpace* cs) { return std::make_shared<PrimitiveControlSampler>(cs, prims); });
  o->si = std::make_shared<oc::SpaceInformation>(o->space, o->cspace);
  o->prop = std::make_shared<DoubleIntegratorPropagator>(o->si, &checker_, settings_.default_mass_kg);
  o->si->setStatePropagator(o->prop);
  o->si->setStateValidityChecker(std::make_shared<TransValidityChecker>(o->si, &checker_));
  // OMPL's planners steer like rattle's: the best of as many sampled primitives as there are.
  const unsigned int k_controls = static_cast<unsigned int>(prims.size());
  o->si->setDirectedControlSamplerAllocator([k_controls](const oc::SpaceInformation* si) {
    return std::make_shared<oc::SimpleDirectedControlSampler>(si, k_controls);
  });
  o->si->setPropagationStepSize(settings_.primitive_duration_s);
  o->si->setMinMaxControlDuration(1, 1);
  o->si->setup();
  ompl_ = std::move(o);
}

std::string GlobalPlanner::goalProblem(const Vec3& g) const {
  TransState x;
  x << g, Vec3::Zero();
  const MotionCheck c = checker_.checkState(x);
  if (c == MotionCheck::kValid) return "";
  std::ostringstream os;
  os << "goal [" << g.transpose() << "] is ";
  switch (c) {
    case MotionCheck::kNotFinite:
      os << "not finite";
      break;
    case MotionCheck::kOutOfBounds:
      os << "outside the world bounds";
      break;
    case MotionCheck::kCollision:
      os << "inside an obstacle (clearance " << world_.clearance(g) << " m, margin " << settings_.clearance_margin_m
         << " m)";
      break;
    default:
      os << toString(c);
  }
  return os.str();
}

MotionCheck GlobalPlanner::checkPlan(const Plan& plan, double t_from) const {
  if (plan.rows.empty()) return MotionCheck::kValid;
  if (plan.rows.size() == 1 || t_from >= plan.duration()) {
    TransState x;
    x << plan.rows.back().r_world, plan.rows.back().v_world;
    return checker_.checkMotion(x, Vec3::Zero(), 0.0);
  }
  for (size_t i = plan.rowAt(std::max(0.0, t_from)); i + 1 < plan.rows.size(); ++i) {
    const double t0 = std::max(t_from, plan.rows[i].t_s);
    const double dt = plan.rows[i + 1].t_s - t0;
    if (dt <= 0.0) continue;
    const MotionCheck c = checker_.checkMotion(plan.stateAt(t0), plan.rows[i].F_world / plan.mass_kg, dt);
    if (c != MotionCheck::kValid) return c;
  }
  return MotionCheck::kValid;
}

namespace {

Plan toPlan(const oc::PathControl& path, double mass) {
  Plan p;
  p.mass_kg = mass;
  double t = 0.0;
  for (size_t i = 0; i < path.getStateCount(); ++i) {
    PlanRow r;
    const TransState x = toTransState(path.getState(i));
    r.t_s = t;
    r.r_world = x.head<3>();
    r.v_world = x.tail<3>();
    if (i < path.getControlCount()) {
      const double* u = path.getControl(i)->as<oc::RealVectorControlSpace::ControlType>()->values;
      r.F_world = Vec3(u[0], u[1], u[2]);
      t += path.getControlDuration(i);
    }
    p.rows.push_back(r);
  }
  return p;
}

ob::PlannerPtr makePlanner(Algorithm a, const oc::SpaceInformationPtr& si, const MotionChecker* checker,
                           const GlobalPlannerSettings& s, unsigned int seed) {
  switch (a) {
    case Algorithm::kRattle: {
      RattleRRT::Params p;
      p.primitives_world = s.primitive_forces_world;
      p.duration_s = s.primitive_duration_s;
      p.position_weight = s.position_weight;
      p.velocity_weight = s.velocity_weight;
      p.goal_bias = s.goal_bias;
      p.max_iterations = s.max_iterations;
      p.seed = seed;
      return std::make_shared<RattleRRT>(si, checker, p);
    }
    case Algorithm::kOmplRrt: {
      auto p = std::make_shared<oc::RRT>(si);
      p->setGoalBias(s.goal_bias);
      return p;
    }
    case Algorithm::kOmplKpiece1: {
      auto p = std::make_shared<oc::KPIECE1>(si);
      p->setGoalBias(s.goal_bias);
      return p;
    }
    case Algorithm::kOmplSst: {
      auto p = std::make_shared<oc::SST>(si);
      p->setGoalBias(s.goal_bias);
      // Radii scaled to this problem (defaults 0.2 / 0.1 merge states whose velocities differ by
      // several primitives, which loses the zero-velocity arrivals the goal needs).
      p->setSelectionRadius(0.02);
      p->setPruningRadius(0.01);
      return p;
    }
    case Algorithm::kOmplEst: {
      auto p = std::make_shared<oc::EST>(si);
      p->setGoalBias(s.goal_bias);
      return p;
    }
    case Algorithm::kOmplPdst: {
      auto p = std::make_shared<oc::PDST>(si);
      p->setGoalBias(s.goal_bias);
      return p;
    }
  }
  return nullptr;
}

}  // namespace

PlanResult GlobalPlanner::plan(const PlanRequest& req) {
  const auto t0 = Clock::now();
  PlanResult res;
  auto finish = [&](PlanStatus st, const std::string& why) {
    res.status = st;
    res.reason = why;
    res.solve_time_s = since(t0);
    return res;
  };
  const double budget = req.time_budget_s > 0.0 ? req.time_budget_s : settings_.time_budget_s;
  if (!std::isfinite(req.mass_kg) || req.mass_kg < settings_.mass_min_kg || req.mass_kg > settings_.mass_max_kg) {
    std::ostringstream os;
    os << "mass " << req.mass_kg << " kg outside [" << settings_.mass_min_kg << ", " << settings_.mass_max_kg << "]";
    return finish(PlanStatus::kInvalidRequest, os.str());
  }
  if (!std::isfinite(budget)) return finish(PlanStatus::kInvalidRequest, "time budget not finite");
  const MotionCheck sc = checker_.checkState(req.start_world);
  if (sc != MotionCheck::kValid) {
    std::ostringstream os;
    os << "start [" << req.start_world.transpose() << "]: " << toString(sc);
    return finish(PlanStatus::kInvalidStart, os.str());
  }
  const std::string gp = goalProblem(req.goal_position_world);
  if (!gp.empty()) return finish(PlanStatus::kInvalidGoal, gp);
  if (!req.goal_velocity_world.allFinite() ||
      (req.goal_velocity_world.cwiseAbs().array() > settings_.velocity_max_world.array()).any()) {
    return finish(PlanStatus::kInvalidGoal, "goal velocity not finite or beyond the velocity limits");
  }

  ompl_->prop->setMass(req.mass_kg);
  auto goal = std::make_shared<TransGoal>(ompl_->si, req.goal_position_world, req.goal_velocity_world,
                                          settings_.goal_position_tolerance_m, settings_.goal_velocity_tolerance_mps);
  if (goal->satisfied(req.start_world)) {
    PlanRow r;
    r.r_world = req.start_world.head<3>();
    r.v_world = req.start_world.tail<3>();
    res.plan.rows.push_back(r);
    res.plan.mass_kg = req.mass_kg;
    res.position_error_m = (r.r_world - req.goal_position_world).norm();
    res.velocity_error_mps = (r.v_world - req.goal_velocity_world).norm();
    res.tree_nodes = 1;
    return finish(PlanStatus::kExactSolution, "start already inside the goal region");
  }

  // One search (first solution), then optional anytime improvement by seeded restarts that keep the
  // shortest plan (ties: least fuel).
  const double deadline = budget;
  bool have = false;
  bool exact = false;
  unsigned int seed = req.seed;
  while (true) {
    const double remaining = (have ? settings_.improve_time_s + res.first_solution_s : deadline) - since(t0);
    if (remaining <= 0.0) break;
    auto pdef = std::make_shared<ob::ProblemDefinition>(ompl_->si);
    ob::ScopedState<> start(ompl_->space);
    fromTransState(req.start_world, start.get());
    pdef->addStartState(start);
    pdef->setGoal(goal);
    if (req.algorithm == Algorithm::kOmplSst) {
      // SST is asymptotically optimal; like every planner here it stops at its first solution.
      auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(ompl_->si);
      objective->setCostThreshold(ob::Cost(std::numeric_limits<double>::infinity()));
      pdef->setOptimizationObjective(objective);
    }
    ob::PlannerPtr planner = makePlanner(req.algorithm, ompl_->si, &checker_, settings_, seed++);
    planner->setProblemDefinition(pdef);
    planner->setup();
    const ob::PlannerStatus st = planner->solve(ob::timedPlannerTerminationCondition(remaining));
    const auto* rrt = dynamic_cast<const RattleRRT*>(planner.get());
    const bool found = st == ob::PlannerStatus::EXACT_SOLUTION;
    const bool approx = st == ob::PlannerStatus::APPROXIMATE_SOLUTION;
    if (!have || found) {
      if (rrt != nullptr) {
        res.tree_nodes = rrt->tree().size();
        res.iterations += rrt->iterations();
      }
    }
    if ((found || (approx && !have)) && pdef->getSolutionPath()) {
      const auto* path = pdef->getSolutionPath()->as<oc::PathControl>();
      Plan p = toPlan(*path, req.mass_kg);
      const bool better = !exact || (found && (p.duration() < res.plan.duration() - 1e-9 ||
                                               (std::abs(p.duration() - res.plan.duration()) <= 1e-9 &&
                                                p.fuel() < res.plan.fuel())));
      if (better || !have) {
        if (exact && found) ++res.improvements;
        res.plan = std::move(p);
        if (req.record_tree && rrt != nullptr) {
          res.tree.clear();
          for (const auto& n : rrt->tree()) {
            if (n.parent >= 0) res.tree.push_back({rrt->tree()[static_cast<size_t>(n.parent)].x.head<3>(), n.x.head<3>()});
          }
        }
      }
      if (found && !exact) res.first_solution_s = since(t0);
      exact = exact || found;
      have = true;
    }
    if (!exact) break;  // the first search used the whole budget
    if (settings_.improve_time_s <= 0.0 || req.algorithm != Algorithm::kRattle) break;
  }

  if (!have) return finish(PlanStatus::kTimeout, "no progress towards the goal within the budget");
  const PlanRow& end = res.plan.rows.back();
  res.position_error_m = (end.r_world - req.goal_position_world).norm();
  res.velocity_error_mps = (end.v_world - req.goal_velocity_world).norm();
  if (settings_.output_dt_s > 0.0) res.plan = res.plan.resampled(settings_.output_dt_s);
  if (exact) return finish(PlanStatus::kExactSolution, "");
  if (!settings_.return_approximate) {
    res.plan.rows.clear();
    return finish(PlanStatus::kTimeout, "no solution within the budget");
  }
  std::ostringstream os;
  os << "budget spent; best branch ends " << res.position_error_m << " m / " << res.velocity_error_mps
     << " m/s from the goal";
  return finish(PlanStatus::kApproximateSolution, os.str());
}

}  // namespace global_planner
}  // namespace rattle
