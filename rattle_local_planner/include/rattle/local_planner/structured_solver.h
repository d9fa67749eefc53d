#pragma once
/// \file
/// A primal-dual interior-point solver of PlannerNlp that solves its Newton systems with the
/// problem's structure (stage_kkt.h: a Riccati recursion over the stages and a Schur complement for
/// the Fisher border) instead of a general sparse LDL^T. The algorithm follows Ipopt's (Waechter and
/// Biegler 2006), written here from the paper: inequality rows with slacks, a log barrier on the
/// variable and slack bounds with the monotone (Fiacco-McCormick) barrier update or the adaptive one
/// (Mehrotra's probing with a monotone fallback, Nocedal, Waechter and Waltz 2009; settings'
/// `barrier`), the fraction-to-the-boundary rule, a filter line search with second-order
/// corrections, and the inertia correction delta_w (the Riccati recursion tells when a stage's
/// reduced Hessian is not positive definite). At every trial point the 7 Fisher entries are set to
/// the values their definition rows ask for (the rows are linear in them), so that those rows, the
/// most non-linear ones, never drive the filter. The Hessian takes a one-sided inequality row's
/// multiplier of the wrong sign as zero (the step changes, the KKT point does not). It works on the NLP scaled like the Ipopt session's cold slot
/// (PlannerNlp::variableScaling / constraintScaling). The same interface as IpoptSession
/// (ipopt_session.h): prepare() then solve(); not thread-safe. SolveResult::kkt_error is the
/// unscaled overall NLP error (dual infeasibility, constraint violation, complementarity) as Ipopt
/// reports it.
#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "rattle/local_planner/ipopt_session.h"
#include "rattle/local_planner/planner_nlp.h"
#include "rattle/local_planner/settings.h"

namespace rattle {
namespace local_planner {

/// Where one structured solve spent its time (s of wall clock) and what it did.
struct StructuredProfile {
  double evaluate_s{0.0};  ///< NLP functions, Jacobian and Hessian (PlannerNlp)
  double assemble_s{0.0};  ///< stage matrices from the sparse values
  double factor_s{0.0};    ///< Riccati recursions and border Schur complements (all inertia trials)
  double solve_s{0.0};     ///< back-substitutions (steps and second-order corrections)
  double line_search_s{0.0};  ///< trial points (function evaluations in the line search)
  double total_s{0.0};
  int iterations{0};
  int factorizations{0};
  int second_order_corrections{0};
  int forced_steps{0};  ///< line search failures taken as a short step (no restoration phase)
  int monotone_iterations{0};  ///< iterations in the adaptive barrier's fixed (monotone) mode
};

class StructuredSession {
 public:
  explicit StructuredSession(const LocalPlannerSettings& settings);
  ~StructuredSession();
  StructuredSession(const StructuredSession&) = delete;
  StructuredSession& operator=(const StructuredSession&) = delete;

  /// The NLP of `p` made current (its structure kept for problems of the same layout). `kind`
  /// selects the start options (cold: bound push 1e-2, barrier 0.1, least-squares multipliers;
  /// warm: the start's multipliers, push 1e-6, barrier 1e-5).
  const PlannerNlp& prepare(StartKind kind, const NlpProblem& p);
  /// Solves from `start` (as IpoptSession::solve: converged, or the best feasible iterate when the
  /// budget expires, the iterations run out or the method fails; kCancelled on *cancel).
  SolveResult solve(const PrimalDual& start, const SolveBudget& budget,
                    const std::atomic<bool>* cancel);
  /// The last solve's profile.
  const StructuredProfile& profile() const { return profile_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  StructuredProfile profile_;
};

}  // namespace local_planner
}  // namespace rattle
