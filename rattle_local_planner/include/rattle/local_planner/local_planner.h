#pragma once
/// \file
/// Information-aware receding-horizon planner (paper eq. "opt"):
/// \f[ \min_{x,u} \sum_{k=0}^{N-1} \|x_k - x^{ref}_k\|_Q^2 + \|u_k\|_R^2 + \|x_N - x^{ref}_N\|_{Q_N}^2
///     + \Gamma^\top \mathrm{diag}\big((B + F)^{-1}\big) \f]
/// subject to x_{k+1} = rk4Step(x_k, u_k, theta_hat), x_0 = the estimated state, the sensitivity
/// recursion of information.h, |u| <= U per axis, velocity and rate boxes, r_k inside the bounds and
/// every (k >= 1, obstacle j): clearance(r_k, E_j) >= robot radius + margins, written exactly with a
/// separating direction n_kj (see README):
/// \f[ n^\top (r_k - c_j) - \sqrt{n^\top Q_j n + \epsilon^2} \ge \rho,\quad |n|^2 \le 1,
///     \quad Q_j = R_j\,\mathrm{diag}(a_j)^2 R_j^\top \f]
/// Solved with Ipopt with exact sparse first and second derivatives, or with the structured
/// interior-point solver (settings.solver, structured_solver.h). plan() builds the NLP
/// (nlp_builder.h, with the start-aware margins of start_aware.h), its starting point
/// (initial_guess.h) and solves it in the Ipopt session (ipopt_session.h) or the structured one. Not thread-safe; one instance
/// per planning thread. Allocation happens per solve (problem set-up), not per Ipopt iteration.
#include <atomic>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rattle/local_planner/information.h"
#include "rattle/local_planner/reference.h"
#include "rattle/local_planner/settings.h"
#include "rattle/local_planner/start_aware.h"
#include "rattle/model/world.h"

namespace rattle {
namespace local_planner {

using model::Input;

enum class PlanStatus {
  kSolved,               ///< converged to the solver tolerance
  kSolvedAcceptable,     ///< converged to Ipopt's acceptable tolerance
  kTimeoutFeasible,      ///< budget exhausted; the best feasible iterate is returned
  kFailedFeasible,       ///< solver failed; the best feasible iterate is returned
  kTimeoutNoFeasible,    ///< budget exhausted before any feasible iterate: no plan
  kFailedNoFeasible,     ///< solver failed (e.g. infeasible problem) without a feasible iterate: no plan
  kCancelled,            ///< stopped by cancel() before it converged: no plan (the caller abandoned it)
  kInvalidInput,         ///< request rejected (invalid_reason, message says more): no plan
};
const char* toString(PlanStatus s);
/// True when the result carries a usable (feasible) plan.
inline bool hasPlan(PlanStatus s) {
  return s == PlanStatus::kSolved || s == PlanStatus::kSolvedAcceptable || s == PlanStatus::kTimeoutFeasible ||
         s == PlanStatus::kFailedFeasible;
}

struct PlanRequest {
  double t0_s{0.0};                       ///< time of x0, on the reference's clock
  State x0{State::Zero()};                ///< current estimated state (world / body frames)
  Theta theta_hat{Theta::Zero()};         ///< current parameter estimate [kg, kg m^2]
  model::Mat4 covariance{model::Mat4::Identity()};  ///< its covariance P (SI^2)
  const ReferenceTrajectory* reference{nullptr};     ///< global plan (not owned)
  model::World world;                     ///< bounds, obstacles, robot radius
  bool override_gamma{false};             ///< use `gamma` instead of CovarWeight (comparison runs)
  Theta gamma{Theta::Zero()};
  /// How long the estimator has tracked the motion before t0 (s; since its motion initialisation,
  /// e.g. the first odometry sample): sets the start of the motion filter's covariance recursion
  /// in the Fisher information (information.h). +inf: the filter is in steady state.
  double motion_tracked_s{std::numeric_limits<double>::infinity()};
  /// World force the tube MPC can execute at the current estimate, N per world axis: its nominal
  /// input box F_max - h_Z(K) (rattle/TubeStatus.tightened_force_max). The plan's world force
  /// R(q_k) F_k stays inside it (settings.world_force_constraint). Unset: no tube status yet, the
  /// planner uses settings.defaultForceMaxWorld() (the tube's untightened box for the robot).
  std::optional<Vec3> force_max_world;
};

/// Why a request is invalid (LocalPlanner::validate).
enum class InvalidReason {
  kNone,
  kEmptyReference,         ///< no reference (global plan) or an empty one
  kStateNotFinite,
  kQuaternionNotUnit,      ///< | |q| - 1 | > model::kUnitQuaternionTolerance
  kThetaNotPositive,
  kCovarianceNotFinite,
  kCovarianceNotSymmetric,
  kCovarianceNotPositiveDefinite,
  kMotionTrackedNegative,  ///< motion_tracked_s NaN or < 0
  kBoundsInvalid,
  kObstacleInvalid,
  kRobotRadiusNegative,
  kGammaInvalid,           ///< an override Gamma not finite or negative
  kForceLimitInvalid,      ///< force_max_world not finite or not positive
};
const char* toString(InvalidReason r);

/// The outcome of LocalPlanner::validate: the reason and a message for people.
struct RequestCheck {
  InvalidReason reason{InvalidReason::kNone};
  std::string message;
  bool valid() const { return reason == InvalidReason::kNone; }
};

struct LocalPlan {
  PlanStatus status{PlanStatus::kInvalidInput};
  InvalidReason invalid_reason{InvalidReason::kNone};  ///< with kInvalidInput: why
  std::string message;
  double t0_s{0.0};
  double dt_s{0.0};
  std::vector<State> x;   ///< N+1 states
  std::vector<Input> u;   ///< N inputs, u_k held on [t_k, t_k+1)
  Theta gamma{Theta::Zero()};        ///< Gamma used
  Vec3 force_max_world{Vec3::Zero()};  ///< world force limit the plan kept (N per world axis)
  Theta fisher_diag{Theta::Zero()};  ///< diag(F) of the plan (the estimator's measurement model)
  Theta predicted_variance{Theta::Zero()};  ///< diag((P^-1 + F)^-1)
  double objective{0.0};
  double solve_time_s{0.0};  ///< wall clock of the solve
  int iterations{0};
  double kkt_error{0.0};     ///< Ipopt's unscaled overall NLP error at the returned point
  double max_constraint_violation{0.0};
  bool warm_started{false};
  /// Clearance the plan keeps from every obstacle at its nodes, beyond the robot radius (the margin, m).
  double required_clearance_m{0.0};
  /// Nodes k >= 1 whose required clearance was lowered because the start state could not meet it
  /// (see startAwareClearance); 0 when the start state is clear of the margin.
  int relaxed_nodes{0};
  /// Nodes k >= 1 whose position bounds were widened for the same reason (see startAwareBounds).
  int relaxed_bound_nodes{0};
  /// Deceleration (m/s^2) at which the last node can stop an approach outside the clearance
  /// (terminal braking, NlpProblem::terminal_brake_accel); 0: off.
  double terminal_brake_accel_mps2{0.0};
  /// How far outside node N's clearance and bounds braking at that deceleration stops the plan
  /// end's approach to the nearest obstacle (along the outward normals at the end itself) or bound
  /// (terminalBrakingReserve; m, < 0: the next plan starting there must relax them); +inf when
  /// braking is off.
  double terminal_brake_reserve_m{std::numeric_limits<double>::infinity()};
  /// The plan's stop past its end (terminal braking on and the last node moving): a straight-line
  /// stop from the last velocity at terminal_brake_accel_mps2, over stop_duration_s (s), under
  /// stop_force_world (N, the prior mass estimate's). The flight loop hands it on with the plan
  /// (model::Trajectory::stop_duration_s), so that the controller, looking past the plan's end,
  /// follows the plan to its end and then this stop. 0 and zero: at rest at the last node.
  double stop_duration_s{0.0};
  Vec3 stop_force_world{Vec3::Zero()};
  /// True when the structured solver failed without a feasible iterate and this is Ipopt's result
  /// on the same problem (LocalPlannerSettings::ipopt_fallback); iterations count both solves.
  bool fallback_solver{false};
};

struct WarmStart;
class IpoptSession;
class StructuredSession;
struct StructuredProfile;

class LocalPlanner {
 public:
  /// `measurement` is the estimator's measurement model (EstimatorSettings::measurementModel()):
  /// the plan's Fisher information and predicted variances use its channels and noise. Throws
  /// std::invalid_argument if the settings are inconsistent and model::ConfigError (naming the
  /// model's origin file and field) if the measurement model is not set or invalid.
  LocalPlanner(const LocalPlannerSettings& settings, const model::MeasurementModel& measurement);
  ~LocalPlanner();
  LocalPlanner(const LocalPlanner&) = delete;
  LocalPlanner& operator=(const LocalPlanner&) = delete;

  /// Plans from req.x0 over the horizon; warm-starts from the previous solution shifted by
  /// round((t0 - previous t0) / dt) steps when settings.warm_start, the layout matches and the
  /// shift is at most N/2 (otherwise a cold start).
  LocalPlan plan(const PlanRequest& req);
  /// Forgets the previous solution (next plan is a cold start).
  void resetWarmStart();
  /// Asks plan() to stop at its next iteration (it then returns kCancelled, no plan). Thread-safe. The request stays until resetCancel(), so a cancel
  /// that arrives just before plan() starts is not lost; plans made meanwhile stop at once.
  void cancel() { cancel_.store(true); }
  void resetCancel() { cancel_.store(false); }
  const LocalPlannerSettings& settings() const { return settings_; }
  /// Where the last plan's solve spent its time, with the structured solver (nullptr with Ipopt).
  const StructuredProfile* structuredProfile() const;
  const model::MeasurementModel& measurementModel() const { return measurement_; }
  /// Gamma that plan() would use for this request.
  Theta gammaFor(const PlanRequest& req) const;
  /// Validation of a request (valid() when it may be planned).
  RequestCheck validate(const PlanRequest& req) const;

 private:
  LocalPlannerSettings settings_;
  model::MeasurementModel measurement_;
  std::unique_ptr<WarmStart> warm_;
  std::unique_ptr<IpoptSession> session_;            ///< settings.solver == kIpopt
  std::unique_ptr<IpoptSession> fallback_;           ///< structured solver's fallback, made on first use
  std::unique_ptr<StructuredSession> structured_;    ///< settings.solver == kStructured
  std::atomic<bool> cancel_{false};
};

}  // namespace local_planner
}  // namespace rattle
