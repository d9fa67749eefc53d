#include "rattle/local_planner/local_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "rattle/local_planner/covar_weight.h"
#include "rattle/local_planner/initial_guess.h"
#include "rattle/local_planner/ipopt_session.h"
#include "rattle/local_planner/nlp_builder.h"
#include "rattle/local_planner/planner_nlp.h"
#include "rattle/local_planner/start_aware.h"
#include "rattle/local_planner/structured_solver.h"
#include "rattle/model/rigid_body.h"

namespace rattle {
namespace local_planner {

const char* toString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kSolvedAcceptable: return "solved_acceptable";
    case PlanStatus::kTimeoutFeasible: return "timeout_feasible";
    case PlanStatus::kFailedFeasible: return "failed_feasible";
    case PlanStatus::kTimeoutNoFeasible: return "timeout_no_feasible";
    case PlanStatus::kFailedNoFeasible: return "failed_no_feasible";
    case PlanStatus::kCancelled: return "cancelled";
    case PlanStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

const char* toString(InvalidReason r) {
  switch (r) {
    case InvalidReason::kNone: return "none";
    case InvalidReason::kEmptyReference: return "empty_reference";
    case InvalidReason::kStateNotFinite: return "state_not_finite";
    case InvalidReason::kQuaternionNotUnit: return "quaternion_not_unit";
    case InvalidReason::kThetaNotPositive: return "theta_not_positive";
    case InvalidReason::kCovarianceNotFinite: return "covariance_not_finite";
    case InvalidReason::kCovarianceNotSymmetric: return "covariance_not_symmetric";
    case InvalidReason::kCovarianceNotPositiveDefinite: return "covariance_not_positive_definite";
    case InvalidReason::kMotionTrackedNegative: return "motion_tracked_negative";
    case InvalidReason::kBoundsInvalid: return "bounds_invalid";
    case InvalidReason::kObstacleInvalid: return "obstacle_invalid";
    case InvalidReason::kRobotRadiusNegative: return "robot_radius_negative";
    case InvalidReason::kGammaInvalid: return "gamma_invalid";
    case InvalidReason::kForceLimitInvalid: return "force_limit_invalid";
  }
  return "unknown";
}

LocalPlanner::LocalPlanner(const LocalPlannerSettings& settings, const model::MeasurementModel& measurement)
    : settings_(settings), measurement_(measurement) {
  if (settings_.horizon_steps < 2 || !(settings_.dt_s > 0.0)) {
    throw std::invalid_argument("LocalPlanner: horizon_steps must be >= 2 and dt > 0");
  }
  measurement_.validate();  // model::ConfigError naming the estimator settings' file and field
  if (settings_.solver == SolverMethod::kStructured) {
    structured_.reset(new StructuredSession(settings_));
  } else {
    session_.reset(new IpoptSession(settings_));
  }
}

LocalPlanner::~LocalPlanner() = default;

void LocalPlanner::resetWarmStart() { warm_.reset(); }

const StructuredProfile* LocalPlanner::structuredProfile() const {
  return structured_ ? &structured_->profile() : nullptr;
}

Theta LocalPlanner::gammaFor(const PlanRequest& req) const {
  if (req.override_gamma) return req.gamma;
  return covarWeight(req.covariance.diagonal(), settings_.weighting);
}

RequestCheck LocalPlanner::validate(const PlanRequest& req) const {
  auto bad = [](InvalidReason r, std::string m) { return RequestCheck{r, std::move(m)}; };
  using R = InvalidReason;
  if (req.reference == nullptr || req.reference->empty()) return bad(R::kEmptyReference, "empty reference (global plan)");
  if (!req.x0.allFinite()) return bad(R::kStateNotFinite, "state is not finite");
  if (!model::isUnitQuaternion(req.x0.segment<4>(model::kQuat))) {
    return bad(R::kQuaternionNotUnit, "state quaternion is not unit");
  }
  if (!req.theta_hat.allFinite() || (req.theta_hat.array() <= 0.0).any()) {
    return bad(R::kThetaNotPositive, "parameter estimate not positive");
  }
  if (!req.covariance.allFinite()) return bad(R::kCovarianceNotFinite, "covariance is not finite");
  if (std::isnan(req.motion_tracked_s) || req.motion_tracked_s < 0.0) {
    return bad(R::kMotionTrackedNegative, "motion_tracked_s is not >= 0");
  }
  if ((req.covariance - req.covariance.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * std::max(1.0, req.covariance.cwiseAbs().maxCoeff())) {
    return bad(R::kCovarianceNotSymmetric, "covariance is not symmetric");
  }
  Eigen::LLT<model::Mat4> llt(req.covariance);
  if (llt.info() != Eigen::Success) return bad(R::kCovarianceNotPositiveDefinite, "covariance is not positive definite");
  if (!req.world.bounds.valid()) return bad(R::kBoundsInvalid, "world bounds are invalid");
  for (const auto& e : req.world.obstacles) {
    if (!e.valid()) return bad(R::kObstacleInvalid, "obstacle '" + e.id + "' invalid: " + e.invalidReason());
  }
  if (!(req.world.robot_radius >= 0.0)) return bad(R::kRobotRadiusNegative, "robot radius is negative");
  if (req.override_gamma && (!req.gamma.allFinite() || (req.gamma.array() < 0.0).any())) {
    return bad(R::kGammaInvalid, "Gamma override must be finite and non-negative");
  }
  if (req.force_max_world && (!req.force_max_world->allFinite() || !(req.force_max_world->array() > 0.0).all())) {
    return bad(R::kForceLimitInvalid, "executable world force limit must be positive and finite");
  }
  return RequestCheck{};
}

namespace {

/// Below this last-node speed (m/s) the plan ends at rest: no stop past its end.
constexpr double kStopSpeed_mps = 1e-6;

/// The plan at the NLP point w: states (unit quaternions) and inputs, its Fisher information and
/// predicted variances, objective and largest constraint violation.
void extractPlan(const PlannerNlp& nlp, const Eigen::VectorXd& w, const PlanRequest& req, LocalPlan* out) {
  const NlpProblem& p = nlp.problem();
  const int N = p.N;
  out->x.resize(static_cast<size_t>(N + 1));
  out->u.resize(static_cast<size_t>(N));
  for (int k = 0; k <= N; ++k) {
    State xk = w.segment<model::kNx>(nlp.blockIndex(k));
    model::normalizeQuat(xk);
    out->x[static_cast<size_t>(k)] = xk;
    if (k < N) out->u[static_cast<size_t>(k)] = w.segment<model::kNu>(nlp.blockIndex(k) + PlannerNlp::kU);
  }
  const Mat4 F = planFisher(out->x, out->u, req.theta_hat, p.dt, p.fisher_model);
  out->fisher_diag = F.diagonal();
  out->predicted_variance = (req.covariance.inverse() + F).inverse().diagonal();
  out->objective = nlp.objective(w.data());
  out->max_constraint_violation = nlp.maxViolation(w.data());
}

}  // namespace

LocalPlan LocalPlanner::plan(const PlanRequest& req) {
  const auto t_start = std::chrono::steady_clock::now();
  // The budget covers the whole plan: building the problem and the guess as well as the solve.
  const SolveBudget budget(settings_.wall_time_budget_s, settings_.budget_clock);
  LocalPlan out;
  out.t0_s = req.t0_s;
  out.dt_s = settings_.dt_s;
  const RequestCheck check = validate(req);
  if (!check.valid()) {
    out.status = PlanStatus::kInvalidInput;
    out.invalid_reason = check.reason;
    out.message = check.message;
    return out;
  }
  out.gamma = gammaFor(req);
  const PlanProblem problem = buildProblem(settings_, measurement_, req, &out);

  // Warm start from the previous solution when it overlaps this plan enough, else cold.
  const int shift = warmShift(settings_.warm_start ? warm_.get() : nullptr, req.t0_s, problem.nlp);
  const StartKind kind = shift >= 0 ? StartKind::kWarm : StartKind::kCold;
  const PlannerNlp& nlp = structured_ ? structured_->prepare(kind, problem.nlp) : session_->prepare(kind, problem.nlp);
  const PrimalDual start =
      initialGuess(nlp, warm_.get(), shift, problem.force_ball_n, req.world.obstacles, structured_ != nullptr);
  out.warm_started = shift >= 0;

  SolveResult res = structured_ ? structured_->solve(start, budget, &cancel_) : session_->solve(start, budget, &cancel_);
  const PlannerNlp* solved = &nlp;
  if (structured_ && settings_.ipopt_fallback && res.status == PlanStatus::kFailedNoFeasible && !budget.expired() &&
      !cancel_.load()) {
    // The structured method can fail on a hard non-convex start where Ipopt's inertia-corrected
    // filter method still finds a plan (seen at an extreme Gamma): the same problem and start.
    if (!fallback_) fallback_.reset(new IpoptSession(settings_));
    const PlannerNlp& ip = fallback_->prepare(StartKind::kCold, problem.nlp);
    SolveResult again = fallback_->solve(start, budget, &cancel_);
    again.iterations += res.iterations;
    out.fallback_solver = true;
    res = std::move(again);
    solved = &ip;
  }
  out.status = res.status;
  out.message = res.message;
  out.iterations = res.iterations;
  out.kkt_error = res.kkt_error;

  if (hasPlan(out.status)) {
    extractPlan(*solved, res.plan, req, &out);
    out.terminal_brake_reserve_m = terminalBrakingReserve(problem.nlp, req.world.obstacles, out.x.back());
    // The stop past the plan's end that the flight loop flies if no plan follows (LocalPlan::stop_*).
    const Vec3 v_end = out.x.back().segment<3>(model::kVel);
    const double a_stop = out.terminal_brake_accel_mps2, speed = v_end.norm();
    if (a_stop > 0.0 && speed > kStopSpeed_mps) {
      out.stop_duration_s = speed / a_stop;
      out.stop_force_world = -req.theta_hat(0) * a_stop / speed * v_end;
    }
    // The final iterate (converged or not) and its multipliers seed the next plan.
    const PrimalDual& fin = res.final_point;
    // (Not from the fallback's: the next plan is the structured solver's again, from a cold start.)
    if (res.finalized && !out.fallback_solver && fin.w.allFinite() && fin.lambda.allFinite()) {
      if (!warm_) warm_.reset(new WarmStart);
      warm_->t0_s = req.t0_s;
      warm_->num_obstacles = nlp.numObstacles();
      warm_->point = std::move(res.final_point);
    } else {
      warm_.reset();
    }
  } else {
    warm_.reset();
  }
  out.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace local_planner
}  // namespace rattle
