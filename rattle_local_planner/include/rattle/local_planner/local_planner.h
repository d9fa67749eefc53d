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
/// Solved with Ipopt with exact sparse first and second derivatives. Not thread-safe; one instance
/// per planning thread. Allocation happens per solve (problem set-up), not per Ipopt iteration.
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "rattle/local_planner/information.h"
#include "rattle/local_planner/reference.h"
#include "rattle/local_planner/settings.h"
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
  kInvalidInput,         ///< request rejected (message says why): no plan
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
};

struct LocalPlan {
  PlanStatus status{PlanStatus::kInvalidInput};
  std::string message;
  double t0_s{0.0};
  double dt_s{0.0};
  std::vector<State> x;   ///< N+1 states
  std::vector<Input> u;   ///< N inputs, u_k held on [t_k, t_k+1)
  Theta gamma{Theta::Zero()};        ///< Gamma used
  Theta fisher_diag{Theta::Zero()};  ///< diag(F) of the plan
  Theta predicted_variance{Theta::Zero()};  ///< diag((P^-1 + F)^-1)
  double objective{0.0};
  double solve_time_s{0.0};  ///< wall clock of the solve
  int iterations{0};
  double kkt_error{0.0};     ///< Ipopt's unscaled overall NLP error at the returned point
  double max_constraint_violation{0.0};
  bool warm_started{false};
};

class PlannerNlp;

class LocalPlanner {
 public:
  /// Throws std::invalid_argument if the settings are inconsistent.
  explicit LocalPlanner(const LocalPlannerSettings& settings);
  ~LocalPlanner();
  LocalPlanner(const LocalPlanner&) = delete;
  LocalPlanner& operator=(const LocalPlanner&) = delete;

  /// Plans from req.x0 over the horizon; warm-starts from the previous solution shifted by
  /// round((t0 - previous t0) / dt) steps when settings.warm_start, the layout matches and the
  /// shift is at most N/2 (otherwise a cold start).
  LocalPlan plan(const PlanRequest& req);
  /// Forgets the previous solution (next plan is a cold start).
  void resetWarmStart();
  /// Asks a plan() running on another thread to stop at its next iteration (it then returns as
  /// on a timeout: the best feasible iterate, or none). Thread-safe; the request is cleared when
  /// the next plan() starts.
  void cancel() { cancel_.store(true); }
  const LocalPlannerSettings& settings() const { return settings_; }
  /// Gamma that plan() would use for this request.
  Theta gammaFor(const PlanRequest& req) const;
  /// Validation of a request ("" when valid).
  std::string validate(const PlanRequest& req) const;

 private:
  struct WarmStart;
  LocalPlannerSettings settings_;
  std::unique_ptr<WarmStart> warm_;
  struct Solver;
  std::unique_ptr<Solver> solver_;
  std::atomic<bool> cancel_{false};
};

}  // namespace local_planner
}  // namespace rattle
