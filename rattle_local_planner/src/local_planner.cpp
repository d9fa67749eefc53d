#include "rattle/local_planner/local_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <coin/IpIpoptApplication.hpp>

#include "rattle/local_planner/covar_weight.h"
#include "rattle/local_planner/planner_nlp.h"
#include "rattle/local_planner/stage_model.h"
#include "rattle/model/limits.h"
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

struct LocalPlanner::WarmStart {
  double t0_s{0.0};
  int num_obstacles{0};
  Eigen::VectorXd w, zl, zu, lambda;
};

/// Two Ipopt applications, one per start kind: the NLP scaling method is fixed when Ipopt builds
/// its objects, and the cold and warm starts use different ones. Each keeps its last NLP so that
/// a problem with the same layout is re-solved with ReOptimizeTNLP and the same structure: the
/// sparse solver's symbolic analysis (about 9 ms) is then done once, not per plan.
struct LocalPlanner::Solver {
  struct Slot {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
    Ipopt::SmartPtr<PlannerNlp> nlp;
    /// Ipopt has built (and factorised) the structure of `nlp`: only then can it be re-solved
    /// with warm_start_same_structure (a solve stopped at iteration 0 leaves no structure).
    bool structure_ready{false};
  };
  Slot cold, warm;
};

namespace {

/// Fractions of the acceleration available in every direction that the start-state-aware clearance
/// and bounds assume: nearly all of it to stop a motion into the margin (anything less lets the plan
/// go deeper than it must), half of it (and half the speed limit) to leave the margin, the rest
/// staying free for the tangential motion.
constexpr double kBrakeAuthority = 0.9;
constexpr double kEscapeAuthority = 0.5;

/// Separating direction for point p and an ellipsoid: the outward normal at the nearest surface point.
Vec3 initialNormal(const model::Ellipsoid& e, const Vec3& p) {
  Vec3 closest;
  const double d = model::signedDistance(e, p, &closest);
  Vec3 n = p - closest;
  if (d < 0.0) n = -n;
  if (n.norm() < 1e-9) {
    const Vec3 local = e.world_R_ellipsoid.conjugate() * (p - e.center_world);
    n = e.world_R_ellipsoid * local.cwiseQuotient(e.semi_axes.cwiseAbs2());
  }
  if (n.norm() < 1e-12) n = Vec3::UnitX();
  return n.normalized();
}

/// Saturated PD wrench towards a reference state (cold-start guess only).
Input trackingInput(const State& x, const State& ref, const Theta& theta, const Vec3& f_max, const Vec3& tau_max) {
  // Measured on the bench's cold starts (with the excitation below): 0.2 / 0.9 -> 38 iterations
  // median, against 41 with 0.05 / 0.45 and 42-44 with stiffer gains.
  constexpr double kP = 0.2;  // 1/s^2: natural frequency about 0.45 rad/s
  constexpr double kD = 0.9;  // 1/s: critical damping
  const Eigen::Quaterniond q = model::quatFromState(x);
  const Vec3 a_world = kP * (ref.segment<3>(model::kPos) - x.segment<3>(model::kPos)) +
                       kD * (ref.segment<3>(model::kVel) - x.segment<3>(model::kVel));
  Input u;
  u.head<3>() = (q.conjugate() * (theta(0) * a_world)).cwiseMax(-f_max).cwiseMin(f_max);
  Eigen::Quaterniond e = model::quatFromState(ref).conjugate() * q;
  const Vec3 err = e.w() >= 0.0 ? Vec3(e.vec()) : Vec3(-e.vec());
  const Vec3 alpha = -2.0 * kP * err - kD * x.segment<3>(model::kOmega);
  u.tail<3>() = theta.tail<3>().cwiseProduct(alpha).cwiseMax(-tau_max).cwiseMin(tau_max);
  return u;
}

}  // namespace

namespace {

/// Lower bound on a distance-like coordinate d(t) that starts at d0 with rate rate0: while it
/// falls it is braked at m.brake_accel_mps2, then driven outwards at m.escape_accel_mps2 until its
/// rate reaches max(rate0, m.escape_speed_mps).
double escapeDistance(double d0, double rate0, const EscapeModel& m, double t) {
  double d = d0, rate = rate0;
  if (rate < 0.0) {  // braking
    if (!(m.brake_accel_mps2 > 0.0)) return d + rate * t;
    const double tb = std::min(t, -rate / m.brake_accel_mps2);
    d += rate * tb + 0.5 * m.brake_accel_mps2 * tb * tb;
    rate += m.brake_accel_mps2 * tb;
    t -= tb;
  }
  const double v_cap = std::max(rate, m.escape_speed_mps);
  if (!(m.escape_accel_mps2 > 0.0)) return d + rate * t;
  const double ta = std::min(t, std::max(0.0, (v_cap - rate) / m.escape_accel_mps2));
  d += rate * ta + 0.5 * m.escape_accel_mps2 * ta * ta;
  rate += m.escape_accel_mps2 * ta;
  return d + rate * (t - ta);
}

}  // namespace

std::vector<double> startAwareClearance(const State& x0, const model::World& world, double rho, int N, double dt_s,
                                        const EscapeModel& escape, double slack_m) {
  std::vector<double> out(static_cast<size_t>(N + 1), rho);
  const Vec3 r0 = x0.segment<3>(model::kPos);
  const Vec3 v0 = x0.segment<3>(model::kVel);
  for (const auto& e : world.obstacles) {
    const double d0 = model::signedDistance(e, r0);
    const double rate0 = initialNormal(e, r0).dot(v0);  // rate of change of the distance at x0
    for (int k = 0; k <= N; ++k) {
      const double d = escapeDistance(d0, rate0, escape, k * dt_s);
      double& rk = out[static_cast<size_t>(k)];
      rk = std::min(rk, d - slack_m);
    }
  }
  return out;
}

void startAwareBounds(const State& x0, const model::Bounds& bounds, int N, double dt_s, const EscapeModel& escape,
                      std::vector<Vec3>* lower, std::vector<Vec3>* upper) {
  lower->assign(static_cast<size_t>(N + 1), bounds.min);
  upper->assign(static_cast<size_t>(N + 1), bounds.max);
  const Vec3 r0 = x0.segment<3>(model::kPos);
  const Vec3 v0 = x0.segment<3>(model::kVel);
  for (int k = 0; k <= N; ++k) {
    const double t = k * dt_s;
    for (int i = 0; i < 3; ++i) {
      const double d_lo = escapeDistance(r0(i) - bounds.min(i), v0(i), escape, t);
      const double d_hi = escapeDistance(bounds.max(i) - r0(i), -v0(i), escape, t);
      (*lower)[static_cast<size_t>(k)](i) = bounds.min(i) + std::min(0.0, d_lo);
      (*upper)[static_cast<size_t>(k)](i) = bounds.max(i) - std::min(0.0, d_hi);
    }
  }
}

LocalPlanner::LocalPlanner(const LocalPlannerSettings& settings, const model::MeasurementModel& measurement)
    : settings_(settings), measurement_(measurement), solver_(new Solver) {
  if (settings_.horizon_steps < 2 || !(settings_.dt_s > 0.0)) {
    throw std::invalid_argument("LocalPlanner: horizon_steps must be >= 2 and dt > 0");
  }
  measurement_.validate();  // model::ConfigError naming the estimator settings' file and field
  for (bool warm : {false, true}) {
    auto& app = warm ? solver_->warm.app : solver_->cold.app;
    app = IpoptApplicationFactory();
    auto opt = app->Options();
    opt->SetIntegerValue("print_level", settings_.print_level);
    opt->SetStringValue("sb", "yes");
    opt->SetNumericValue("tol", settings_.tolerance);
    opt->SetNumericValue("constr_viol_tol", settings_.constraint_tolerance);
    opt->SetNumericValue("acceptable_tol", 100.0 * settings_.tolerance);
    opt->SetIntegerValue("max_iter", settings_.max_iterations);
    opt->SetStringValue("mu_strategy", "adaptive");
    opt->SetStringValue("linear_solver", "mumps");
    opt->SetStringValue("hessian_approximation", settings_.exact_hessian ? "exact" : "limited-memory");
    if (warm) {
      opt->SetStringValue("warm_start_init_point", "yes");
      opt->SetNumericValue("warm_start_bound_push", 1e-6);
      opt->SetNumericValue("warm_start_slack_bound_push", 1e-6);
      opt->SetNumericValue("warm_start_mult_bound_push", 1e-6);
      opt->SetNumericValue("mu_init", 1e-5);
      // Warm: Ipopt's gradient-based scaling. Measured on the bench's warm chains: 8 iterations
      // median, 40/40 converged, against 11 and 39/40 with the range scaling used for cold starts.
      opt->SetStringValue("nlp_scaling_method", "gradient-based");
    } else {
      opt->SetStringValue("warm_start_init_point", "no");
      opt->SetNumericValue("mu_init", 0.1);
      // Cold: variables scaled by their ranges (PlannerNlp::get_scaling_parameters). Measured on the
      // bench's cold starts: 64 iterations median, 12/12 converged, against ~200 and 10/12 with the
      // gradient-based default.
      opt->SetStringValue("nlp_scaling_method", "user-scaling");
    }
    if (app->Initialize() != Ipopt::Solve_Succeeded) {
      throw std::invalid_argument("LocalPlanner: Ipopt failed to initialise");
    }
  }
}

LocalPlanner::~LocalPlanner() = default;

void LocalPlanner::resetWarmStart() { warm_.reset(); }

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

LocalPlan LocalPlanner::plan(const PlanRequest& req) {
  const auto t_start = std::chrono::steady_clock::now();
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
  const int N = settings_.horizon_steps;
  const double dt = settings_.dt_s;
  out.gamma = gammaFor(req);
  // What the tube can execute, never more than the untightened box of the robot's body limits; the
  // plan uses world_force_fraction of it, the rest is the tube's room to steer its nominal back
  // onto the plan.
  const Vec3 f_world_default = settings_.defaultForceMaxWorld();
  out.force_max_world = settings_.world_force_fraction *
                        (req.force_max_world ? req.force_max_world->cwiseMin(f_world_default) : f_world_default);
  const bool world_limited = settings_.world_force_constraint != WorldForceConstraint::kNone;
  // Largest force norm the plan can ask at any attitude, and the acceleration available in every direction.
  const double f_norm_max =
      world_limited ? std::min(settings_.force_max_body.norm(),
                               settings_.world_force_constraint == WorldForceConstraint::kBall
                                   ? model::forceBallRadius(out.force_max_world)
                                   : out.force_max_world.norm())
                    : settings_.force_max_body.norm();
  const double f_ball =
      world_limited ? std::min(settings_.force_max_body.minCoeff(), model::forceBallRadius(out.force_max_world))
                    : settings_.force_max_body.minCoeff();

  // ---- problem data
  NlpProblem p;
  p.N = N;
  p.dt = dt;
  p.x0 = req.x0;
  model::normalizeQuat(p.x0);
  p.theta = req.theta_hat;
  p.reference.resize(static_cast<size_t>(N + 1));
  Eigen::Quaterniond q_prev = model::quatFromState(p.x0);
  for (int k = 0; k <= N; ++k) {
    State r = req.reference->sample(req.t0_s + k * dt);
    Eigen::Quaterniond q = model::quatFromState(r);
    if (q.coeffs().dot(q_prev.coeffs()) < 0.0) q.coeffs() = -q.coeffs();
    model::setQuat(r, q);
    q_prev = q;
    p.reference[static_cast<size_t>(k)] = r;
  }
  p.q_stage << settings_.weight_position, settings_.weight_velocity, settings_.weight_attitude,
      settings_.weight_omega;
  p.q_terminal = settings_.terminal_scale * p.q_stage;
  p.r_input << settings_.weight_force, settings_.weight_torque;
  p.information = InformationCost::make(settings_, req.covariance, out.gamma);
  p.fisher_model = FisherModel::make(measurement_, req.theta_hat, dt, N, req.motion_tracked_s);
  for (int q = 0; q < kNf; ++q) {
    int a, b;
    fisherEntry(q, &a, &b);
    p.fisher_scale(q) = 1.0 / std::sqrt(settings_.weighting.variance_floor(a) * settings_.weighting.variance_floor(b));
  }
  for (const auto& e : req.world.obstacles) {
    NlpProblem::Obstacle o;
    o.center_world = e.center_world;
    const Mat3 R = e.world_R_ellipsoid.normalized().toRotationMatrix();
    o.shape = R * e.semi_axes.cwiseAbs2().asDiagonal() * R.transpose();
    p.obstacles.push_back(o);
  }
  double margin = settings_.obstacle_margin_m;
  if (settings_.inter_sample_margin) {
    margin += 0.5 * dt * (settings_.velocity_max_world.norm() + 0.5 * dt * f_norm_max / req.theta_hat(0));
  }
  p.clearance = req.world.robot_radius + margin;
  out.required_clearance_m = margin;
  p.support_epsilon = settings_.support_epsilon_m;
  const Vec3 r0 = p.x0.segment<3>(model::kPos);
  p.position_min = req.world.bounds.min.cwiseMin(r0);
  p.position_max = req.world.bounds.max.cwiseMax(r0);
  {  // The plan starts at x0 as it is (tracking error, noise): where x0 is inside the obstacle margin
     // or the bounds, or heads out faster than it can brake, node k gets what braking and then an
     // escape along the outward normal reach by t_k (escapeDistance), rising to the full clearance
     // and bounds. The body box and the executable world box both contain the ball of radius
     // f_ball, so that acceleration is available in every direction at any attitude.
    const double a_ball = f_ball / req.theta_hat(0);
    EscapeModel escape;
    escape.brake_accel_mps2 = kBrakeAuthority * a_ball;
    escape.escape_accel_mps2 = kEscapeAuthority * a_ball;
    escape.escape_speed_mps = kEscapeAuthority * settings_.velocity_max_world.minCoeff();
    p.clearance_per_node = startAwareClearance(p.x0, req.world, p.clearance, N, dt, escape, p.support_epsilon);
    for (int k = 1; k <= N; ++k) {
      if (p.clearance_per_node[static_cast<size_t>(k)] < p.clearance) ++out.relaxed_nodes;
    }
    startAwareBounds(p.x0, req.world.bounds, N, dt, escape, &p.position_min_per_node, &p.position_max_per_node);
    for (int k = 1; k <= N; ++k) {
      const size_t kn = static_cast<size_t>(k);
      if ((p.position_min_per_node[kn].array() < req.world.bounds.min.array()).any() ||
          (p.position_max_per_node[kn].array() > req.world.bounds.max.array()).any()) {
        ++out.relaxed_bound_nodes;
      }
    }
  }
  p.velocity_max = settings_.velocity_max_world.cwiseMax(p.x0.segment<3>(model::kVel).cwiseAbs());
  p.omega_max = settings_.omega_max_body.cwiseMax(p.x0.segment<3>(model::kOmega).cwiseAbs());
  p.velocity_scale = settings_.velocity_max_world;
  p.omega_scale = settings_.omega_max_body;
  p.force_max = settings_.force_max_body;
  p.torque_max = settings_.torque_max_body;
  p.force_constraint = settings_.world_force_constraint;
  p.force_max_world = out.force_max_world;
  // Scales a guessed body force at attitude x into the executable world limit (cold guesses only).
  auto intoWorldLimit = [&p](const State& x, Input* u) {
    Vec3 f = u->head<3>();
    if (p.force_constraint == WorldForceConstraint::kWorldBox) {
      const Vec3 fw = model::quatFromState(x).normalized() * f;
      const double ratio = (fw.cwiseAbs().array() / p.force_max_world.array()).maxCoeff();
      if (ratio > 1.0) f /= ratio;
    } else if (p.force_constraint == WorldForceConstraint::kBall) {
      const double rad = model::forceBallRadius(p.force_max_world);
      if (f.norm() > rad) f *= rad / f.norm();
    }
    u->head<3>() = f;
  };

  const int nobs = static_cast<int>(p.obstacles.size());
  const int B = PlannerNlp::kBlock;
  int shift = -1;
  if (settings_.warm_start && warm_ && warm_->num_obstacles == nobs && warm_->zl.size() == warm_->w.size()) {
    shift = static_cast<int>(std::lround((req.t0_s - warm_->t0_s) / dt));
    // With little overlap left (e.g. the periodic replan after T_l = N dt) the shifted solution
    // and its multipliers are a worse start than the cold guess.
    if (shift < 0 || 2 * shift > N) shift = -1;
  }
  if (shift >= 0 && warm_->w.size() != PlannerNlp::numVariablesFor(p)) shift = -1;
  Solver::Slot& slot = shift >= 0 ? solver_->warm : solver_->cold;
  const bool reuse = Ipopt::IsValid(slot.nlp) && slot.structure_ready && slot.nlp->sameLayout(p);
  if (reuse) {
    slot.nlp->setProblem(p);
  } else {
    slot.nlp = new PlannerNlp(p);
  }
  PlannerNlp* nlp = Ipopt::GetRawPtr(slot.nlp);
  const int nvar = nlp->numVariables();

  // ---- starting point: the previous solution shifted, or the reference
  Eigen::VectorXd& w = nlp->start;
  for (int k = 0; k <= N; ++k) {
    const int b = nlp->blockIndex(k);
    if (shift >= 0 && k + shift <= N) {
      w.segment(b, B) = warm_->w.segment(nlp->blockIndex(k + shift), B);
    } else if (shift >= 0) {
      w.segment(b, B) = warm_->w.segment(nlp->blockIndex(N), B);
      w.segment<3>(b + model::kVel).setZero();
      w.segment<3>(b + model::kOmega).setZero();
    } else {
      w.segment(b, B).setZero();
    }
    if (k + shift >= N) w.segment<6>(b + PlannerNlp::kU).setZero();
  }
  // Roll the dynamics out from the actual state so that the guess satisfies them: with the
  // shifted inputs (warm), or a saturated PD tracker where there are none (cold, tail), plus an
  // excitation (cold only): forces alternating in sign every step (mass information) and
  // torques oscillating with period `period_s` (inertia information). Sensitivities and the
  // Fisher total follow from the rolled-out guess.
  const Eigen::VectorXd w_shifted = w;
  auto roll = [&](double force_amp, double torque_amp, double period_s, bool envelope) {
    w = w_shifted;
    State xk = p.x0;
    const Vec3 dir = Vec3::Ones() / std::sqrt(3.0);
    for (int k = 0; k <= N; ++k) {
      w.segment<13>(nlp->blockIndex(k)) = xk;
      if (k == N) break;
      Input uk = w.segment<6>(nlp->blockIndex(k) + PlannerNlp::kU);
      if (shift < 0 || k + shift >= N) {
        uk = trackingInput(xk, p.reference[static_cast<size_t>(k + 1)], p.theta, p.force_max, p.torque_max);
        if (shift < 0) {
          const double env = envelope ? std::sin(M_PI * (k + 0.5) / N) : 1.0;
          const double sgn = ((k % 2 == 0) ? 1.0 : -1.0) * env;
          const double ph = env * std::sin(2.0 * M_PI * (k + 0.5) * dt / period_s);
          uk.head<3>() = (uk.head<3>() + sgn * force_amp * dir).cwiseMax(-p.force_max).cwiseMin(p.force_max);
          uk.tail<3>() = (uk.tail<3>() + ph * torque_amp * Vec3::Ones()).cwiseMax(-p.torque_max).cwiseMin(p.torque_max);
        }
        intoWorldLimit(xk, &uk);
      }
      w.segment<6>(nlp->blockIndex(k) + PlannerNlp::kU) = uk;
      xk = model::rk4Step(xk, uk, p.theta, dt);
    }
    w.segment<13>(0) = p.x0;
    w.segment<6>(nlp->blockIndex(N) + PlannerNlp::kU).setZero();
    w.segment<kNinfo>(PlannerNlp::kS).setZero();
    for (int k = 0; k < N; ++k) {
      const int b = nlp->blockIndex(k), bn = nlp->blockIndex(k + 1);
      w.segment<kNinfo>(bn + PlannerNlp::kS) =
          informationStep(p.fisher_model, k, w.segment<13>(b), w.segment<13>(bn), w.segment<6>(b + PlannerNlp::kU),
                          p.theta, dt, w.segment<kNinfo>(b + PlannerNlp::kS));
    }
    std::vector<double> c(static_cast<size_t>(nlp->numConstraints()));
    w.segment<kNf>(nlp->fisherIndex()).setZero();
    nlp->constraints(w.data(), c.data());
    for (int q = 0; q < kNf; ++q) w(nlp->fisherIndex() + q) = -c[static_cast<size_t>(nlp->fisherRow() + q)];
    // Merit of the guess: the objective plus a penalty on exceeded velocity and rate bounds.
    double pen = 0.0;
    for (int k = 1; k <= N; ++k) {
      const int b = nlp->blockIndex(k);
      for (int i = 0; i < 3; ++i) {
        pen += std::pow(std::max(0.0, std::abs(w(b + model::kVel + i)) - p.velocity_max(i)) / p.velocity_max(i), 2);
        pen += std::pow(std::max(0.0, std::abs(w(b + model::kOmega + i)) - p.omega_max(i)) / p.omega_max(i), 2);
      }
    }
    return nlp->objective(w.data()) + 1e3 * pen;
  };
  if (shift < 0) {
    // Cold start: choose the excitation by coordinate search on the merit (about 80 roll-outs,
    // 3 ms). Measured on the bench's 12 cold starts: 38 iterations median and 66 at most, against
    // 64 and 363 from the bare tracking guess.
    const double fm = f_ball, tm = p.torque_max.minCoeff();
    double bf = 0.0, bt = 0.0, bp = 2.4;
    bool be = false;
    double best = roll(0.0, 0.0, bp, be);
    for (int pass = 0; pass < 2; ++pass) {
      for (bool e : {false, true}) {
        for (double af : {0.0, 0.25, 0.5, 0.75, 1.0}) {
          const double v = roll(af * fm, bt, bp, e);
          if (v < best) { best = v; bf = af * fm; be = e; }
        }
      }
      for (double at : {0.0, 0.05, 0.1, 0.2, 0.35, 0.5}) {
        for (double per : {1.2, 1.8, 2.4, 3.6, 4.8}) {
          const double v = roll(bf, at * tm, per, be);
          if (v < best) { best = v; bt = at * tm; bp = per; }
        }
      }
    }
    roll(bf, bt, bp, be);
  } else {
    roll(0.0, 0.0, 1.0, false);
  }
  for (int k = 1; k <= N; ++k) {
    const Vec3 pk = w.segment<3>(nlp->blockIndex(k));
    for (int j = 0; j < nobs; ++j) {
      w.segment<3>(nlp->normalIndex(k, j)) = initialNormal(req.world.obstacles[static_cast<size_t>(j)], pk);
    }
  }
  if (shift >= 0) {
    const int m = nlp->numConstraints();
    nlp->start_zl = Eigen::VectorXd::Constant(nvar, 1e-6);
    nlp->start_zu = Eigen::VectorXd::Constant(nvar, 1e-6);
    nlp->start_lambda = Eigen::VectorXd::Zero(m);
    for (int k = 0; k + shift <= N; ++k) {
      nlp->start_zl.segment(nlp->blockIndex(k), B) = warm_->zl.segment(nlp->blockIndex(k + shift), B);
      nlp->start_zu.segment(nlp->blockIndex(k), B) = warm_->zu.segment(nlp->blockIndex(k + shift), B);
      constexpr int R = PlannerNlp::kRowsPerStage;
      if (k + shift < N) nlp->start_lambda.segment(R * k, R) = warm_->lambda.segment(R * (k + shift), R);
      const int RF = PlannerNlp::forceRowsPerStage(p.force_constraint);
      if (k + shift < N && RF > 0 && warm_->lambda.size() == m) {
        nlp->start_lambda.segment(nlp->forceRow(k), RF) = warm_->lambda.segment(nlp->forceRow(k + shift), RF);
      }
      if (k >= 1) {
        for (int j = 0; j < nobs; ++j) {
          nlp->start_zl.segment<3>(nlp->normalIndex(k, j)) = warm_->zl.segment<3>(nlp->normalIndex(k + shift, j));
          nlp->start_zu.segment<3>(nlp->normalIndex(k, j)) = warm_->zu.segment<3>(nlp->normalIndex(k + shift, j));
          const int r_new = nlp->obstacleRow(k, j);
          const int r_old = nlp->obstacleRow(k + shift, j);
          nlp->start_lambda.segment<2>(r_new) = warm_->lambda.segment<2>(r_old);
        }
      }
    }
    // The Fisher total and its definition rows carry over as they are.
    nlp->start_zl.segment<kNf>(nlp->fisherIndex()) = warm_->zl.segment<kNf>(nlp->fisherIndex());
    nlp->start_zu.segment<kNf>(nlp->fisherIndex()) = warm_->zu.segment<kNf>(nlp->fisherIndex());
    nlp->start_lambda.segment<kNf>(nlp->fisherRow()) = warm_->lambda.segment<kNf>(nlp->fisherRow());
    nlp->start_has_multipliers = true;
    out.warm_started = true;
  }
  const auto deadline = t_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(settings_.wall_time_budget_s));
  // ---- solve
  nlp->feasibility_tolerance = std::max(10.0 * settings_.constraint_tolerance, 1e-6);
  nlp->deadline = deadline;
  nlp->cancel = &cancel_;
  Ipopt::ApplicationReturnStatus rs = Ipopt::Internal_Error;
  auto solve = [&](bool same_structure) {
    slot.app->Options()->SetStringValue("warm_start_same_structure", same_structure ? "yes" : "no");
    try {
      rs = same_structure ? slot.app->ReOptimizeTNLP(slot.nlp) : slot.app->OptimizeTNLP(slot.nlp);
    } catch (const std::exception& e) {
      rs = Ipopt::NonIpopt_Exception_Thrown;
      out.message = std::string("solver exception: ") + e.what();
    } catch (...) {  // Ipopt's own exceptions (e.g. a refused warm start) are not std::exception
      rs = Ipopt::Unrecoverable_Exception;
    }
  };
  solve(reuse);
  if (reuse && (rs == Ipopt::Unrecoverable_Exception || rs == Ipopt::NonIpopt_Exception_Thrown ||
                rs == Ipopt::Internal_Error)) {
    // Re-solving on the kept structure failed: build it anew once.
    const Eigen::VectorXd w0 = nlp->start, zl0 = nlp->start_zl, zu0 = nlp->start_zu, l0 = nlp->start_lambda;
    const bool mult = nlp->start_has_multipliers;
    nlp->setProblem(p);
    nlp->start = w0;
    nlp->start_zl = zl0;
    nlp->start_zu = zu0;
    nlp->start_lambda = l0;
    nlp->start_has_multipliers = mult;
    nlp->feasibility_tolerance = std::max(10.0 * settings_.constraint_tolerance, 1e-6);
    nlp->deadline = deadline;
    nlp->cancel = &cancel_;
    solve(false);
  }
  slot.structure_ready = nlp->outcome.finalized && nlp->outcome.iterations > 0;
  const auto& oc = nlp->outcome;
  out.iterations = oc.iterations;
  out.kkt_error = oc.kkt_error;

  const bool timeout = rs == Ipopt::User_Requested_Stop || rs == Ipopt::Maximum_CpuTime_Exceeded;
  const Eigen::VectorXd* sol = nullptr;
  if (rs == Ipopt::User_Requested_Stop && cancel_.load()) {
    out.status = PlanStatus::kCancelled;
  } else if (rs == Ipopt::Solve_Succeeded && oc.finalized) {
    out.status = PlanStatus::kSolved;
    sol = &oc.w;
  } else if (rs == Ipopt::Solved_To_Acceptable_Level && oc.finalized) {
    out.status = PlanStatus::kSolvedAcceptable;
    sol = &oc.w;
  } else if (oc.best_feasible) {
    out.status = timeout ? PlanStatus::kTimeoutFeasible : PlanStatus::kFailedFeasible;
    sol = &oc.best_w;
  } else {
    out.status = timeout ? PlanStatus::kTimeoutNoFeasible : PlanStatus::kFailedNoFeasible;
  }
  out.message = (out.message.empty() ? std::string() : out.message + "; ") + "Ipopt return status " +
                std::to_string(static_cast<int>(rs));

  if (sol != nullptr) {
    out.x.resize(static_cast<size_t>(N + 1));
    out.u.resize(static_cast<size_t>(N));
    for (int k = 0; k <= N; ++k) {
      State xk = sol->segment<13>(nlp->blockIndex(k));
      model::normalizeQuat(xk);
      out.x[static_cast<size_t>(k)] = xk;
      if (k < N) out.u[static_cast<size_t>(k)] = sol->segment<6>(nlp->blockIndex(k) + PlannerNlp::kU);
    }
    const Mat4 F = planFisher(out.x, out.u, req.theta_hat, dt, p.fisher_model);
    out.fisher_diag = F.diagonal();
    out.predicted_variance = (req.covariance.inverse() + F).inverse().diagonal();
    out.objective = nlp->objective(sol->data());
    out.max_constraint_violation = nlp->maxViolation(sol->data());
    // The final iterate (converged or not) and its multipliers seed the next plan.
    if (oc.finalized && oc.w.allFinite() && oc.lambda.allFinite()) {
      if (!warm_) warm_.reset(new WarmStart);
      warm_->t0_s = req.t0_s;
      warm_->num_obstacles = nobs;
      warm_->w = oc.w;
      warm_->zl = oc.zl;
      warm_->zu = oc.zu;
      warm_->lambda = oc.lambda;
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
