#pragma once
/// \file
/// The Ipopt side of the local planner. Two Ipopt applications, one per start kind (the NLP scaling
/// method is fixed when Ipopt builds its objects, and cold and warm starts use different ones),
/// with their options from the settings. Each slot keeps its NLP so that a problem of the same
/// layout is re-solved with ReOptimizeTNLP on the kept structure (the sparse solver's symbolic
/// analysis is then done once, not per plan; Ipopt also keeps the scaling factors of the slot's
/// first solve); a refused re-solve is retried once from scratch. The session owns the solve
/// state (start point, deadline, cancel flag, best feasible iterate) and maps Ipopt's outcome to
/// a PlanStatus. Not thread-safe (one per planner).
#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "rattle/local_planner/local_planner.h"
#include "rattle/local_planner/planner_nlp.h"
#include "rattle/local_planner/settings.h"

namespace rattle {
namespace local_planner {

enum class StartKind { kCold, kWarm };

/// What one solve gave.
struct SolveResult {
  PlanStatus status{PlanStatus::kFailedNoFeasible};  ///< never kInvalidInput
  std::string message;     ///< Ipopt's return status (after an exception's text, if one was thrown)
  int iterations{0};
  double kkt_error{0.0};   ///< Ipopt's unscaled overall NLP error at the final iterate
  /// The returned point when hasPlan(status): the final iterate when converged, else the best
  /// feasible iterate seen (all constraints re-evaluated).
  Eigen::VectorXd plan;
  bool finalized{false};   ///< Ipopt finalised the solve: `final_point` holds the final iterate and its multipliers
  PrimalDual final_point;
};

class IpoptSession {
 public:
  /// Throws std::invalid_argument when Ipopt cannot be initialised.
  explicit IpoptSession(const LocalPlannerSettings& settings);
  ~IpoptSession();
  IpoptSession(const IpoptSession&) = delete;
  IpoptSession& operator=(const IpoptSession&) = delete;

  /// The NLP of `p` in the slot of `kind`, made current: the slot's kept NLP with p's data when its
  /// structure can be re-solved (same layout, built by a previous solve), else a new one.
  const PlannerNlp& prepare(StartKind kind, const NlpProblem& p);
  /// Solves the current NLP from `start` until it converges, `budget` expires or `*cancel` is set
  /// (then kCancelled). Exceptions from the solver become a status (and a message), never escape.
  SolveResult solve(const PrimalDual& start, const SolveBudget& budget,
                    const std::atomic<bool>* cancel);

 private:
  class Tnlp;
  struct Slot;
  std::unique_ptr<Slot> cold_, warm_;
  Slot* current_{nullptr};
  bool reuse_{false};
  double feasibility_tolerance_{1e-6};
};

}  // namespace local_planner
}  // namespace rattle
