#include "rattle/local_planner/ipopt_session.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpIpoptCalculatedQuantities.hpp>
#include <coin/IpIpoptData.hpp>
#include <coin/IpTNLP.hpp>

namespace rattle {
namespace local_planner {

/// PlannerNlp in Ipopt's TNLP form, with the state of one solve: the start point, the deadline and
/// cancel flag (checked at every iteration), the final iterate and the best feasible iterate seen.
class IpoptSession::Tnlp : public Ipopt::TNLP {
 public:
  explicit Tnlp(const NlpProblem& p) : nlp(p) {}

  PlannerNlp nlp;

  struct Outcome {
    Ipopt::SolverReturn status{Ipopt::INTERNAL_ERROR};
    PrimalDual point;
    double kkt_error{0.0};
    int iterations{0};
    bool finalized{false};
    bool best_feasible{false};
    Eigen::VectorXd best_w;
    double best_objective{0.0};
  };
  Outcome outcome;

  void begin(const PrimalDual& start, const SolveBudget* budget, const std::atomic<bool>* cancel,
             double feasibility_tolerance) {
    start_ = &start;
    budget_ = budget;
    cancel_ = cancel;
    feasibility_tolerance_ = feasibility_tolerance;
    outcome = Outcome();
    have_last_jac_w_ = false;
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = nlp.numVariables();
    m = nlp.numConstraints();
    nnz_jac_g = nlp.jacobianNonzeros();
    nnz_h_lag = nlp.hessianNonzeros();
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    nlp.variableBounds(x_l, x_u);
    nlp.constraintBounds(g_l, g_u);
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override {
    if (init_x) std::copy(start_->w.data(), start_->w.data() + n, x);
    if (init_z || init_lambda) {
      if (!start_->has_multipliers) return false;
      if (init_z) {
        std::copy(start_->zl.data(), start_->zl.data() + n, z_L);
        std::copy(start_->zu.data(), start_->zu.data() + n, z_U);
      }
      if (init_lambda) std::copy(start_->lambda.data(), start_->lambda.data() + m, lambda);
    }
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj_value) override {
    obj_value = nlp.objective(x);
    return std::isfinite(obj_value);
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* grad_f) override {
    nlp.objectiveGradient(x, grad_f);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    nlp.constraints(x, g);
    return std::all_of(g, g + m, [](double v) { return std::isfinite(v); });
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      nlp.jacobian(nullptr, iRow, jCol, nullptr);
    } else {
      nlp.jacobian(x, nullptr, nullptr, values);
      last_jac_w_ = Eigen::Map<const Eigen::VectorXd>(x, n);
      have_last_jac_w_ = true;
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) override {
    if (values == nullptr) {
      nlp.hessian(nullptr, 0.0, nullptr, iRow, jCol, nullptr);
    } else {
      nlp.hessian(x, obj_factor, lambda, nullptr, nullptr, values);
    }
    return true;
  }
  bool get_scaling_parameters(Ipopt::Number& obj_scaling, bool& use_x_scaling, Ipopt::Index, Ipopt::Number* x_scaling,
                              bool& use_g_scaling, Ipopt::Index, Ipopt::Number* g_scaling) override {
    obj_scaling = 1.0;
    use_x_scaling = true;
    nlp.variableScaling(x_scaling);
    use_g_scaling = true;
    nlp.constraintScaling(x_scaling, g_scaling);
    return true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    // The point of the last Jacobian evaluation is the current iterate.
    if (have_last_jac_w_) keepIfBestFeasible(last_jac_w_, false);
    if (cancel_ != nullptr && cancel_->load()) return false;
    return budget_ == nullptr || !budget_->expired();
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* z_L,
                         const Ipopt::Number* z_U, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number* lambda,
                         Ipopt::Number, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    outcome.status = status;
    outcome.finalized = true;
    outcome.point.w = Eigen::Map<const Eigen::VectorXd>(x, n);
    outcome.point.zl = Eigen::Map<const Eigen::VectorXd>(z_L, n);
    outcome.point.zu = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    outcome.point.lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    outcome.point.has_multipliers = true;
    outcome.iterations = ip_data ? ip_data->iter_count() : 0;
    outcome.kkt_error = ip_cq ? ip_cq->unscaled_curr_nlp_error() : std::nan("");
    keepIfBestFeasible(outcome.point.w, true);
  }

 private:
  /// Keeps w as the best feasible iterate when it is feasible and better (or, for the final
  /// iterate, no worse) than the one kept.
  void keepIfBestFeasible(const Eigen::VectorXd& w, bool ties) {
    if (nlp.maxViolation(w.data()) > feasibility_tolerance_) return;
    const double obj = nlp.objective(w.data());
    if (!std::isfinite(obj)) return;
    if (!outcome.best_feasible || obj < outcome.best_objective || (ties && obj == outcome.best_objective)) {
      outcome.best_feasible = true;
      outcome.best_w = w;
      outcome.best_objective = obj;
    }
  }

  const PrimalDual* start_{nullptr};
  const SolveBudget* budget_{nullptr};  // the caller's, alive for the solve
  const std::atomic<bool>* cancel_{nullptr};
  double feasibility_tolerance_{1e-6};
  Eigen::VectorXd last_jac_w_;
  bool have_last_jac_w_{false};
};

struct IpoptSession::Slot {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<Tnlp> tnlp;
  /// Ipopt has built (and factorised) the structure of `tnlp`: only then can it be re-solved with
  /// warm_start_same_structure (a solve stopped at iteration 0 leaves no structure).
  bool structure_ready{false};
};

IpoptSession::IpoptSession(const LocalPlannerSettings& settings)
    : cold_(new Slot), warm_(new Slot),
      feasibility_tolerance_(std::max(10.0 * settings.constraint_tolerance, 1e-6)) {
  for (bool warm : {false, true}) {
    auto& app = (warm ? warm_ : cold_)->app;
    app = IpoptApplicationFactory();
    auto opt = app->Options();
    opt->SetIntegerValue("print_level", settings.print_level);
    opt->SetStringValue("sb", "yes");
    opt->SetNumericValue("tol", settings.tolerance);
    opt->SetNumericValue("constr_viol_tol", settings.constraint_tolerance);
    opt->SetNumericValue("acceptable_tol", 100.0 * settings.tolerance);
    opt->SetIntegerValue("max_iter", settings.max_iterations);
    opt->SetStringValue("mu_strategy", "adaptive");
    opt->SetStringValue("linear_solver", "mumps");
    opt->SetStringValue("hessian_approximation", settings.exact_hessian ? "exact" : "limited-memory");
    if (warm) {
      opt->SetStringValue("warm_start_init_point", "yes");
      opt->SetNumericValue("warm_start_bound_push", 1e-6);
      opt->SetNumericValue("warm_start_slack_bound_push", 1e-6);
      opt->SetNumericValue("warm_start_mult_bound_push", 1e-6);
      opt->SetNumericValue("mu_init", 1e-5);
      // Warm: Ipopt's gradient-based scaling. Measured on the bench's warm chains when chosen (9
      // information states per stage): 8 iterations median, 40/40 converged, against 11 and 39/40
      // with the range scaling used for cold starts.
      opt->SetStringValue("nlp_scaling_method", "gradient-based");
    } else {
      opt->SetStringValue("warm_start_init_point", "no");
      opt->SetNumericValue("mu_init", 0.1);
      // Cold: variables scaled by their ranges (PlannerNlp::variableScaling). Measured on the
      // bench's cold starts when chosen (bare tracking guess, no excitation): 64 iterations median,
      // 12/12 converged, against ~200 and 10/12 with the gradient-based default.
      opt->SetStringValue("nlp_scaling_method", "user-scaling");
    }
    if (app->Initialize() != Ipopt::Solve_Succeeded) {
      throw std::invalid_argument("LocalPlanner: Ipopt failed to initialise");
    }
  }
}

IpoptSession::~IpoptSession() = default;

const PlannerNlp& IpoptSession::prepare(StartKind kind, const NlpProblem& p) {
  Slot& slot = kind == StartKind::kWarm ? *warm_ : *cold_;
  reuse_ = Ipopt::IsValid(slot.tnlp) && slot.structure_ready && slot.tnlp->nlp.sameLayout(p);
  if (reuse_) {
    slot.tnlp->nlp.setProblem(p);
  } else {
    slot.tnlp = new Tnlp(p);
  }
  current_ = &slot;
  return slot.tnlp->nlp;
}

SolveResult IpoptSession::solve(const PrimalDual& start, const SolveBudget& budget,
                                const std::atomic<bool>* cancel) {
  SolveResult res;
  if (current_ == nullptr) {
    res.message = "IpoptSession::solve without prepare()";
    return res;
  }
  Slot& slot = *current_;
  Tnlp& tnlp = *slot.tnlp;
  Ipopt::ApplicationReturnStatus rs = Ipopt::Internal_Error;
  auto run = [&](bool same_structure) {
    tnlp.begin(start, &budget, cancel, feasibility_tolerance_);
    slot.app->Options()->SetStringValue("warm_start_same_structure", same_structure ? "yes" : "no");
    try {
      rs = same_structure ? slot.app->ReOptimizeTNLP(slot.tnlp) : slot.app->OptimizeTNLP(slot.tnlp);
    } catch (const std::exception& e) {
      rs = Ipopt::NonIpopt_Exception_Thrown;
      res.message = std::string("solver exception: ") + e.what();
    } catch (...) {  // Ipopt's own exceptions (e.g. a refused warm start) are not std::exception
      rs = Ipopt::Unrecoverable_Exception;
    }
  };
  run(reuse_);
  if (reuse_ && (rs == Ipopt::Unrecoverable_Exception || rs == Ipopt::NonIpopt_Exception_Thrown ||
                 rs == Ipopt::Internal_Error)) {
    run(false);  // re-solving on the kept structure failed: build it anew once
  }
  const auto& oc = tnlp.outcome;
  slot.structure_ready = oc.finalized && oc.iterations > 0;
  res.iterations = oc.iterations;
  res.kkt_error = oc.kkt_error;
  res.finalized = oc.finalized;
  if (oc.finalized) res.final_point = oc.point;

  const bool timeout = rs == Ipopt::User_Requested_Stop || rs == Ipopt::Maximum_CpuTime_Exceeded;
  if (rs == Ipopt::User_Requested_Stop && cancel != nullptr && cancel->load()) {
    res.status = PlanStatus::kCancelled;
  } else if (rs == Ipopt::Solve_Succeeded && oc.finalized) {
    res.status = PlanStatus::kSolved;
    res.plan = oc.point.w;
  } else if (rs == Ipopt::Solved_To_Acceptable_Level && oc.finalized) {
    res.status = PlanStatus::kSolvedAcceptable;
    res.plan = oc.point.w;
  } else if (oc.best_feasible) {
    res.status = timeout ? PlanStatus::kTimeoutFeasible : PlanStatus::kFailedFeasible;
    res.plan = oc.best_w;
  } else {
    res.status = timeout ? PlanStatus::kTimeoutNoFeasible : PlanStatus::kFailedNoFeasible;
  }
  res.message = (res.message.empty() ? std::string() : res.message + "; ") + "Ipopt return status " +
                std::to_string(static_cast<int>(rs));
  return res;
}

}  // namespace local_planner
}  // namespace rattle
