#include "rattle/local_planner/structured_solver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <vector>

#include "rattle/local_planner/stage_kkt.h"

namespace rattle {
namespace local_planner {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr double kInfBound = 1e19;
// Ipopt's defaults (Waechter and Biegler 2006, section 2 and 3; the option names in brackets).
constexpr double kKappaEps = 10.0;     // barrier_tol_factor
constexpr double kKappaMu = 0.2;       // mu_linear_decrease_factor
constexpr double kThetaMu = 1.5;       // mu_superlinear_decrease_power
constexpr double kTauMin = 0.99;       // tau_min
constexpr double kKappaSigma = 1e10;   // kappa_sigma
constexpr double kGammaTheta = 1e-5;   // gamma_theta
constexpr double kGammaPhi = 1e-8;     // gamma_phi
constexpr double kDelta = 1.0;         // delta (switching condition)
constexpr double kSTheta = 1.1;        // s_theta
constexpr double kSPhi = 2.3;          // s_phi
constexpr double kEta = 1e-8;          // eta_phi (Armijo)
constexpr double kGammaAlpha = 0.05;   // alpha_min_frac
constexpr double kKappaD = 1e-5;       // kappa_d (damping of one-sided bounds)
constexpr double kSMax = 100.0;        // s_max (scaling of the dual and complementarity errors)
constexpr int kMaxSoc = 4;             // max_soc
constexpr double kKappaSoc = 0.99;     // kappa_soc
constexpr double kDeltaW0 = 1e-4;      // first_hessian_perturbation
constexpr double kDeltaWMin = 1e-20;   // min_hessian_perturbation
constexpr double kDeltaWMax = 1e40;    // max_hessian_perturbation
// perturb_dec_fact: Ipopt's is 1/3. The information term makes most iterations away from the
// solution need delta_w, and the steps' convergence is then bound by how fast delta_w falls.
// Measured on the bench's problems (median iterations x factorisations per iteration, with the
// first trial at the decreased delta, below): 1/3: cold 34 x 1.44, warm 9 x 1.09, overlap
// 13 x 1.12; 0.2: 24 x 1.66, 8 x 1.18, 13 x 1.17; 0.1: 22 x 1.94, 8 x 1.36, 12 x 1.25;
// 0.05: 20 x 2.23, 8 x 1.40, 14 x 1.35.
constexpr double kKappaWMinus = 0.2;
constexpr double kDeltaWRestart = 1e-10;  // see the inertia correction in solve()
constexpr double kKappaWPlus = 8.0;
constexpr double kKappaWPlusBar = 100.0;
constexpr double kMultInitMax = 1e3;   // constr_mult_init_max
// Adaptive barrier (Nocedal, Waechter and Waltz 2009; Ipopt's mu_strategy adaptive with the
// probing oracle and the KKT-error globalisation).
constexpr double kKappaRed = 0.9999;   // adaptive_mu_kkterror_red_fact
constexpr int kRefs = 4;               // adaptive_mu_kkterror_red_iters
constexpr double kMonotoneInit = 0.8;  // adaptive_mu_monotone_init_factor
constexpr double kSigmaMax = 100.0;    // sigma_max
constexpr double kMuMaxFactor = 1e3;   // mu_max_fact
constexpr double kMuMax = 1e5;         // mu_max
constexpr double kMuMin = 1e-11;       // mu_min
// Proximal weight on the separating directions n_kj in the Newton matrix (not in the NLP, so the
// optimum is unchanged): for an obstacle far away n is free inside a region and has no curvature
// but its barrier terms', and the warm guess puts it on its bounds (unit outward normals), so
// undamped Newton steps in n were huge and oscillated. Measured on the ISS warm chains (3 replans
// from t0 = 0 and 30 s): 47-215 iterations without, 11-27 with 1e-2, 13-23 with 1e-3, 15-26 with
// 3e-2, 25-47 with 1e-1, 250-400 with 1.
constexpr double kNormalProximal = 1e-2;
// With the adaptive barrier the weight is min(1e-2, 10 mu): mu falls to its floor within a few
// iterations there, and a fixed 1e-2 then swamps the barrier's curvature (about mu) in n, so that the
// last dual residual in n shrinks by about 1e-4 per iteration (warm chains stuck at 400 iterations
// with a KKT error of 1.1-1.4e-6). Measured on the bench (median / max iterations, cold, warm,
// overlap): 10 mu: 30/67, 12/17, 15/56; 1 mu: 30/91, 48/113, 24/100; 30 mu: 34/73, 15/19, 15/66;
// 1000 mu: 94/219, 86/106, 89/311.
constexpr double kNormalProximalPerMu = 10.0;

}  // namespace

struct StructuredSession::Impl {
  explicit Impl(const LocalPlannerSettings& s) : settings(s), fork_join(s.solver_threads >= 2) {}
  LocalPlannerSettings settings;
  ForkJoin fork_join;  ///< the helper thread (solver.threads = 2), or none
  StartKind kind{StartKind::kCold};
  std::unique_ptr<PlannerNlp> nlp;
  std::unique_ptr<StageKkt> kkt;
  std::vector<int> jr, jc, hr, hc;
  std::vector<double> jv, hv;
  int n{0}, m{0};
  // Scaling (scaled x = d w, scaled c = g c) and bounds (scaled).
  Eigen::VectorXd d, g, xl, xu, wl, wu, gl, gu;
  std::vector<char> fixed, hasL, hasU, eq, ineq, hasSL, hasSU;
  std::vector<char> damped, undamped;  ///< variables that receive the inertia correction delta_w (and the others)
  bool has_undamped{false};

  void build(const NlpProblem& p) {
    nlp.reset(new PlannerNlp(p));
    n = nlp->numVariables();
    m = nlp->numConstraints();
    jr.resize(static_cast<size_t>(nlp->jacobianNonzeros()));
    jc.resize(jr.size());
    jv.resize(jr.size());
    hr.resize(static_cast<size_t>(nlp->hessianNonzeros()));
    hc.resize(hr.size());
    hv.resize(hr.size());
    nlp->jacobian(nullptr, jr.data(), jc.data(), nullptr);
    nlp->hessian(nullptr, 0.0, nullptr, hr.data(), hc.data(), nullptr);
    setBounds();
    damped.assign(static_cast<size_t>(n), 1);
    undamped.assign(static_cast<size_t>(n), 0);
    has_undamped = nlp->numObstacles() > 0;
    if (has_undamped) {
      for (int i = nlp->normalIndex(1, 0); i < n; ++i) {
        damped[static_cast<size_t>(i)] = 0;
        undamped[static_cast<size_t>(i)] = 1;
      }
    }
    kkt.reset(new StageKkt(*nlp, fixed, eq, jr, jc, hr, hc));
  }

  void setBounds() {
    d.resize(n);
    g.resize(m);
    nlp->variableScaling(d.data());
    nlp->constraintScaling(d.data(), g.data());
    wl.resize(n);
    wu.resize(n);
    nlp->variableBounds(wl.data(), wu.data());
    Eigen::VectorXd cl(m), cu(m);
    nlp->constraintBounds(cl.data(), cu.data());
    classify(wl, wu, d, &fixed, &hasL, &hasU, &xl, &xu);
    classify(cl, cu, g, &eq, &hasSL, &hasSU, &gl, &gu);
    ineq.resize(eq.size());
    for (size_t r = 0; r < eq.size(); ++r) ineq[r] = !eq[r];
    // The scaled NLP's Jacobian and Hessian entries: the unscaled ones times these (no division per entry).
    jscale.resize(jr.size());
    for (size_t i = 0; i < jr.size(); ++i) jscale[i] = g(jr[i]) / d(jc[i]);
    hscale.resize(hr.size());
    for (size_t i = 0; i < hr.size(); ++i) hscale[i] = 1.0 / (d(hr[i]) * d(hc[i]));
  }
  std::vector<double> jscale, hscale;

  /// Equal bounds (fixed variables, equality rows), finite lower and upper bounds (when not equal)
  /// and the scaled bounds.
  static void classify(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const Eigen::VectorXd& scale,
                       std::vector<char>* equal, std::vector<char>* has_lo, std::vector<char>* has_hi,
                       Eigen::VectorXd* slo, Eigen::VectorXd* shi) {
    const size_t len = static_cast<size_t>(lo.size());
    equal->assign(len, 0);
    has_lo->assign(len, 0);
    has_hi->assign(len, 0);
    *slo = lo.cwiseProduct(scale);
    *shi = hi.cwiseProduct(scale);
    for (int i = 0; i < lo.size(); ++i) {
      const size_t si = static_cast<size_t>(i);
      (*equal)[si] = lo(i) == hi(i);
      (*has_lo)[si] = !(*equal)[si] && lo(i) > -kInfBound;
      (*has_hi)[si] = !(*equal)[si] && hi(i) < kInfBound;
    }
  }

  // --- evaluations on the scaled NLP ---
  Eigen::VectorXd w_;  // unscaled point
  const Eigen::VectorXd& unscaled(const Eigen::VectorXd& x) {
    w_ = x.cwiseQuotient(d);
    for (int i = 0; i < n; ++i) {
      if (fixed[static_cast<size_t>(i)]) w_(i) = wl(i);
    }
    return w_;
  }
  double objective(const Eigen::VectorXd& x) { return nlp->objective(unscaled(x).data()); }
  void constraints(const Eigen::VectorXd& x, Eigen::VectorXd* c) {
    c->resize(m);
    nlp->constraints(unscaled(x).data(), c->data());
    *c = c->cwiseProduct(g);
  }
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd* gr) {
    gr->resize(n);
    nlp->objectiveGradient(unscaled(x).data(), gr->data());
    *gr = gr->cwiseQuotient(d);
  }
  void jacobian(const Eigen::VectorXd& x, ForkJoin* fj) {
    nlp->jacobian(unscaled(x).data(), nullptr, nullptr, jv.data(), fj);
    for (size_t i = 0; i < jv.size(); ++i) jv[i] *= jscale[i];
  }
  void hessian(const Eigen::VectorXd& x, const Eigen::VectorXd& y, ForkJoin* fj) {
    Eigen::VectorXd lam = y.cwiseProduct(g);
    // A one-sided inequality row's multiplier has one sign at a KKT point (y = v_U - v_L): <= 0 on a
    // row bounded below, >= 0 on one bounded above. Away from it the Newton steps can give it the
    // other sign, and the row's curvature then enters the Hessian with the wrong sign: on the
    // separation rows and |n|^2 <= 1 (convex in n with the right sign) it made the separating
    // directions n swing through the obstacle and back for tens of iterations. So the Hessian takes
    // such a multiplier as 0 (the step only: the KKT conditions, and the Hessian at the solution,
    // are unchanged). Measured on the bench (median / p95 ms, median / max iterations): cold
    // 69 / 194 ms, 23 / 77 -> 49 / 119 ms, 17 / 63; warm 21.0 / 40.6 ms, 8 / 18 unchanged;
    // overlap 31.9 / 76.9 ms, 13 / 39 -> 29.7 / 61.5 ms, 12 / 39.
    for (int r = 0; r < m; ++r) {
      if (!ineq[static_cast<size_t>(r)]) continue;
      const bool lo = hasSL[static_cast<size_t>(r)] != 0, up = hasSU[static_cast<size_t>(r)] != 0;
      if (lo && !up) lam(r) = std::min(lam(r), 0.0);
      if (up && !lo) lam(r) = std::max(lam(r), 0.0);
    }
    nlp->hessian(unscaled(x).data(), 1.0, lam.data(), nullptr, nullptr, hv.data(), fj);
    for (size_t i = 0; i < hv.size(); ++i) hv[i] *= hscale[i];
  }
  // J^T y (free variables only) and J dx.
  void jacT(const Eigen::VectorXd& y, Eigen::VectorXd* out) const {
    out->setZero(n);
    for (size_t i = 0; i < jv.size(); ++i) (*out)(jc[i]) += jv[i] * y(jr[i]);
    for (int i = 0; i < n; ++i) {
      if (fixed[static_cast<size_t>(i)]) (*out)(i) = 0.0;
    }
  }
  void jacTimes(const Eigen::VectorXd& dx, Eigen::VectorXd* out) const {
    out->setZero(m);
    for (size_t i = 0; i < jv.size(); ++i) (*out)(jr[i]) += jv[i] * dx(jc[i]);
  }
  /// The Fisher entries f of a trial point x set to the values its Fisher definition rows ask for
  /// (f - sum_k dF_k / s = 0 is linear in f with unit coefficients and f appears nowhere else in the
  /// rows), so the rows hold exactly at every trial point; c (the constraints at x) follows. An entry
  /// whose value would leave less than the fraction-to-the-boundary tau of its distance to a bound at
  /// `from` keeps its step.
  void projectFisher(const Eigen::VectorXd& from, double tau, Eigen::VectorXd* x, Eigen::VectorXd* c) const {
    const int r0 = nlp->fisherRow(), i0 = nlp->fisherIndex();
    for (int q = 0; q < kNf; ++q) {
      const int r = r0 + q, i = i0 + q;
      const size_t si = static_cast<size_t>(i);
      const double xi = (*x)(i) - d(i) * (*c)(r) / g(r);
      if (hasL[si] && !(xi - xl(i) >= (1.0 - tau) * (from(i) - xl(i)))) continue;
      if (hasU[si] && !(xu(i) - xi >= (1.0 - tau) * (xu(i) - from(i)))) continue;
      (*x)(i) = xi;
      (*c)(r) = 0.0;
    }
  }
  /// Unscaled largest violation of the constraint rows (bounds hold strictly at the iterates).
  double unscaledViolation(const Eigen::VectorXd& c) const {
    double v = 0.0;
    for (int r = 0; r < m; ++r) {
      const double cu = c(r) / g(r);
      const double lo = gl(r) / g(r), hi = gu(r) / g(r);
      v = std::max({v, lo - cu, cu - hi});
    }
    return v;
  }
};

StructuredSession::StructuredSession(const LocalPlannerSettings& settings) : impl_(new Impl(settings)) {}
StructuredSession::~StructuredSession() = default;

const PlannerNlp& StructuredSession::prepare(StartKind kind, const NlpProblem& p) {
  Impl& I = *impl_;
  I.kind = kind;
  if (I.nlp && I.kkt && I.nlp->sameLayout(p)) {
    I.nlp->setProblem(p);
    I.setBounds();
  } else {
    I.build(p);
  }
  return *I.nlp;
}

namespace {

/// The full primal-dual state of the interior-point iteration (scaled NLP).
struct Iterate {
  Eigen::VectorXd x, s, y, zl, zu, vl, vu;
};

}  // namespace

SolveResult StructuredSession::solve(const PrimalDual& start, const SolveBudget& budget,
                                     const std::atomic<bool>* cancel) {
  const auto t_begin = Clock::now();
  profile_ = StructuredProfile();
  SolveResult res;
  if (!impl_->nlp) {
    res.message = "StructuredSession::solve without prepare()";
    return res;
  }
  Impl& I = *impl_;
  const int n = I.n, m = I.m;
  const LocalPlannerSettings& set = I.settings;
  const bool warm = I.kind == StartKind::kWarm && start.has_multipliers;
  // The helper thread, except under a thread-CPU budget (a timing profile emulates one thread).
  ForkJoin* fj = I.fork_join.threaded() && budget.clock() == BudgetClock::kWall ? &I.fork_join : nullptr;
  const double tol = set.tolerance;
  const double feas_tol = std::max(10.0 * set.constraint_tolerance, 1e-6);
  // Ipopt's mu_min (1e-11) under the tolerance's tol / 10: an unreachable tolerance otherwise drove
  // mu to 1e-20, where the slacks' 1 / s overflowed (dual infeasibility inf: no Newton system).
  const double mu_min = std::max(kMuMin, tol / 10.0);
  const int verbose = set.print_level;
  if (start.w.size() != n || (start.has_multipliers && (start.lambda.size() != m || start.zl.size() != n))) {
    res.message = "structured solver: start point of the wrong size";
    return res;
  }

  auto sl = [&](const Eigen::VectorXd& x, int i) { return x(i) - I.xl(i); };
  auto su = [&](const Eigen::VectorXd& x, int i) { return I.xu(i) - x(i); };
  auto tl = [&](const Eigen::VectorXd& s, int r) { return s(r) - I.gl(r); };
  auto tu = [&](const Eigen::VectorXd& s, int r) { return I.gu(r) - s(r); };
  auto isL = [&](int i) { return I.hasL[static_cast<size_t>(i)] != 0; };
  auto isU = [&](int i) { return I.hasU[static_cast<size_t>(i)] != 0; };
  auto isSL = [&](int r) { return I.hasSL[static_cast<size_t>(r)] != 0; };
  auto isSU = [&](int r) { return I.hasSU[static_cast<size_t>(r)] != 0; };
  auto isIneq = [&](int r) { return I.ineq[static_cast<size_t>(r)] != 0; };
  auto isFixed = [&](int i) { return I.fixed[static_cast<size_t>(i)] != 0; };

  // --- starting point ---
  Iterate it;
  const double push = warm ? 1e-6 : 1e-2;
  auto pushInto = [&](double v, double lo, double hi, bool hl, bool hu) {
    if (hl && hu) {
      const double pl = std::min(push * std::max(1.0, std::abs(lo)), push * (hi - lo));
      const double pu = std::min(push * std::max(1.0, std::abs(hi)), push * (hi - lo));
      return std::min(std::max(v, lo + pl), hi - pu);
    }
    if (hl) return std::max(v, lo + push * std::max(1.0, std::abs(lo)));
    if (hu) return std::min(v, hi - push * std::max(1.0, std::abs(hi)));
    return v;
  };
  it.x = start.w.cwiseProduct(I.d);
  for (int i = 0; i < n; ++i) {
    if (isFixed(i)) it.x(i) = I.xl(i);
    else it.x(i) = pushInto(it.x(i), I.xl(i), I.xu(i), isL(i), isU(i));
  }
  Eigen::VectorXd c, grad, jty;
  auto te = Clock::now();
  I.constraints(it.x, &c);
  profile_.evaluate_s += since(te);
  if (!c.allFinite()) {
    res.message = "structured solver: constraints not finite at the start point";
    return res;
  }
  it.s = Eigen::VectorXd::Zero(m);
  for (int r = 0; r < m; ++r) {
    if (isIneq(r)) it.s(r) = pushInto(c(r), I.gl(r), I.gu(r), isSL(r), isSU(r));
  }
  it.zl = Eigen::VectorXd::Zero(n);
  it.zu = Eigen::VectorXd::Zero(n);
  it.vl = Eigen::VectorXd::Zero(m);
  it.vu = Eigen::VectorXd::Zero(m);
  it.y = Eigen::VectorXd::Zero(m);
  const double mult_push = 1e-6;
  if (warm) {
    for (int i = 0; i < n; ++i) {
      if (isL(i)) it.zl(i) = std::max(start.zl(i) / I.d(i), mult_push);
      if (isU(i)) it.zu(i) = std::max(start.zu(i) / I.d(i), mult_push);
    }
    it.y = start.lambda.cwiseQuotient(I.g);
    for (int r = 0; r < m; ++r) {
      if (isSL(r)) it.vl(r) = std::max(-it.y(r), mult_push);
      if (isSU(r)) it.vu(r) = std::max(it.y(r), mult_push);
    }
  } else {
    for (int i = 0; i < n; ++i) {
      if (isL(i)) it.zl(i) = 1.0;
      if (isU(i)) it.zu(i) = 1.0;
    }
    for (int r = 0; r < m; ++r) {
      if (isSL(r)) it.vl(r) = 1.0;
      if (isSU(r)) it.vu(r) = 1.0;
    }
  }

  Eigen::VectorXd bgx(n), bgs(m), rx0(n), rxmu(n), rs0(m), rsmu(m), dx0, ds0, dy0, dxmu, dsmu, dymu;
  const Eigen::VectorXd zero_m = Eigen::VectorXd::Zero(m);
  double mu = warm ? 1e-5 : 0.1;
  const bool adaptive = set.barrier == BarrierStrategy::kAdaptive;
  bool free_mode = true;
  std::vector<double> refs;  // the last kRefs free-mode errors
  auto pushRef = [&](double e) {
    refs.push_back(e);
    if (static_cast<int>(refs.size()) > kRefs) refs.erase(refs.begin());
  };
  auto refMax = [&]() { return refs.empty() ? std::numeric_limits<double>::infinity() : *std::max_element(refs.begin(), refs.end()); };
  // Average complementarity over every bound of a variable or a slack.
  auto avgCompl = [&]() {
    double sum = 0.0;
    int cnt = 0;
    for (int i = 0; i < n; ++i) {
      if (isL(i)) { sum += sl(it.x, i) * it.zl(i); ++cnt; }
      if (isU(i)) { sum += su(it.x, i) * it.zu(i); ++cnt; }
    }
    for (int r = 0; r < m; ++r) {
      if (isSL(r)) { sum += tl(it.s, r) * it.vl(r); ++cnt; }
      if (isSU(r)) { sum += tu(it.s, r) * it.vu(r); ++cnt; }
    }
    return cnt > 0 ? sum / cnt : 0.0;
  };
  double mu_max = kMuMax;  // set at the first iteration
  // Mehrotra's probing: the complementarity the affine-scaling step (d0) would reach with the
  // largest primal and dual steps that keep the bounds, mu_aff; then mu = (mu_aff / mu_avg)^3 mu_avg.
  auto probeMu = [&]() {
    double ap = 1.0, ad = 1.0;
    auto primalLimit = [&](bool has, double dist, double step) {
      if (has && step < 0.0) ap = std::min(ap, -dist / step);
    };
    auto dualLimit = [&](bool has, double z, double dz) {
      if (has && dz < 0.0) ad = std::min(ad, -z / dz);
    };
    // Affine bound-multiplier steps: dz = -z - z / dist * d(dist).
    for (int i = 0; i < n; ++i) {
      primalLimit(isL(i), sl(it.x, i), dx0(i));
      primalLimit(isU(i), su(it.x, i), -dx0(i));
      dualLimit(isL(i), it.zl(i), -it.zl(i) - it.zl(i) / sl(it.x, i) * dx0(i));
      dualLimit(isU(i), it.zu(i), -it.zu(i) + it.zu(i) / su(it.x, i) * dx0(i));
    }
    for (int r = 0; r < m; ++r) {
      primalLimit(isSL(r), tl(it.s, r), ds0(r));
      primalLimit(isSU(r), tu(it.s, r), -ds0(r));
      dualLimit(isSL(r), it.vl(r), -it.vl(r) - it.vl(r) / tl(it.s, r) * ds0(r));
      dualLimit(isSU(r), it.vu(r), -it.vu(r) + it.vu(r) / tu(it.s, r) * ds0(r));
    }
    double sum = 0.0;
    int cnt = 0;
    auto add = [&](bool has, double dist, double step, double z) {
      if (!has) return;
      const double dz = -z - z / dist * step;
      sum += (dist + ap * step) * (z + ad * dz);
      ++cnt;
    };
    for (int i = 0; i < n; ++i) {
      add(isL(i), sl(it.x, i), dx0(i), it.zl(i));
      add(isU(i), su(it.x, i), -dx0(i), it.zu(i));
    }
    for (int r = 0; r < m; ++r) {
      add(isSL(r), tl(it.s, r), ds0(r), it.vl(r));
      add(isSU(r), tu(it.s, r), -ds0(r), it.vu(r));
    }
    const double mu_avg = avgCompl();
    if (cnt == 0 || !(mu_avg > 0.0) || !std::isfinite(sum)) return mu;
    const double sigma = std::min(kSigmaMax, std::pow(std::max(0.0, sum / cnt) / mu_avg, 3.0));
    return std::min(mu_max, std::max(mu_min, sigma * mu_avg));
  };
  double delta_last = 0.0;
  bool last_needed = false;
  Eigen::VectorXd dx, ds, dy, dzl, dzu, dvl, dvu, sigx(n), sigs(m), diagx(n), diags(m);
  Eigen::VectorXd rx(n), rs(m), rE(m), rI(m), cond_rx(n), ry(m), tmp;

  // Solves the full Newton system with the current factorisation (slacks eliminated, weights
  // diags on the inequality rows): [H_x, J_E^T, J_I^T; D_s, -I; J_E; J_I, -I] = (rx, rs, rE, rI).
  auto solveFull = [&](const Eigen::VectorXd& rx_, const Eigen::VectorXd& rs_, const Eigen::VectorXd& rE_,
                       const Eigen::VectorXd& rI_, Eigen::VectorXd* dx_, Eigen::VectorXd* ds_, Eigen::VectorXd* dy_) {
    const auto t0 = Clock::now();
    Eigen::VectorXd w = Eigen::VectorXd::Zero(m);
    for (int r = 0; r < m; ++r) {
      if (isIneq(r)) w(r) = diags(r) * rI_(r) + rs_(r);
    }
    I.jacT(w, &cond_rx);
    cond_rx += rx_;
    for (int r = 0; r < m; ++r) ry(r) = isIneq(r) ? 0.0 : rE_(r);
    I.kkt->solve(cond_rx, ry, dx_, dy_);
    I.jacTimes(*dx_, &tmp);
    ds_->setZero(m);
    for (int r = 0; r < m; ++r) {
      if (isIneq(r)) {
        (*ds_)(r) = tmp(r) - rI_(r);
        (*dy_)(r) = diags(r) * (*ds_)(r) - rs_(r);
      }
    }
    profile_.solve_s += since(t0);
  };

  te = Clock::now();
  I.jacobian(it.x, fj);
  profile_.evaluate_s += since(te);
  if (!warm) {
    // Least-squares multipliers: min |grad f - zl + zu + J^T y|^2 (+ the slacks' part).
    I.gradient(it.x, &grad);
    for (int i = 0; i < n; ++i) diagx(i) = isFixed(i) ? 0.0 : 1.0;
    for (int r = 0; r < m; ++r) diags(r) = isIneq(r) ? 1.0 : 0.0;
    auto ta = Clock::now();
    I.kkt->assemble(nullptr, I.jv.data(), diagx, diags);
    profile_.assemble_s += since(ta);
    ta = Clock::now();
    const bool ok = I.kkt->factor();
    profile_.factor_s += since(ta);
    ++profile_.factorizations;
    if (ok) {
      for (int i = 0; i < n; ++i) rx(i) = isFixed(i) ? 0.0 : -(grad(i) - it.zl(i) + it.zu(i));
      for (int r = 0; r < m; ++r) rs(r) = isIneq(r) ? -(-it.vl(r) + it.vu(r)) : 0.0;
      rE.setZero(m);
      rI.setZero(m);
      Eigen::VectorXd lx, lsl, ly;
      solveFull(rx, rs, rE, rI, &lx, &lsl, &ly);
      if (ly.allFinite() && ly.cwiseAbs().maxCoeff() <= kMultInitMax) it.y = ly;
    }
  }

  // Barrier objective and its gradient (scaled NLP), constraint violation.
  auto barrier = [&](double f, const Eigen::VectorXd& x, const Eigen::VectorXd& s) {
    double phi = f;
    for (int i = 0; i < n; ++i) {
      if (isL(i)) phi -= mu * std::log(sl(x, i)) - (isU(i) ? 0.0 : kKappaD * mu * sl(x, i));
      if (isU(i)) phi -= mu * std::log(su(x, i)) - (isL(i) ? 0.0 : kKappaD * mu * su(x, i));
    }
    for (int r = 0; r < m; ++r) {
      if (isSL(r)) phi -= mu * std::log(tl(s, r)) - (isSU(r) ? 0.0 : kKappaD * mu * tl(s, r));
      if (isSU(r)) phi -= mu * std::log(tu(s, r)) - (isSL(r) ? 0.0 : kKappaD * mu * tu(s, r));
    }
    return phi;
  };
  auto theta = [&](const Eigen::VectorXd& cc, const Eigen::VectorXd& s) {
    double t = 0.0;
    for (int r = 0; r < m; ++r) t += std::abs(isIneq(r) ? cc(r) - s(r) : cc(r));
    return t;
  };

  struct FilterEntry {
    double theta, phi;
  };
  std::vector<FilterEntry> filter;
  double theta_max = 0.0, theta_min = 0.0;
  bool best_feasible = false;
  double best_obj = 0.0;
  Eigen::VectorXd best_w;
  auto keepIfBest = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& cc, double f) {
    if (!std::isfinite(f) || I.unscaledViolation(cc) > feas_tol) return;
    if (!best_feasible || f <= best_obj) {
      best_feasible = true;
      best_obj = f;
      best_w = I.unscaled(x);
    }
  };

  enum class Outcome { kConverged, kMaxIter, kTimeout, kCancelled, kFailed };
  Outcome outcome = Outcome::kMaxIter;
  std::string why;
  double f = 0.0;
  double final_error = std::nan("");
  int consecutive_forced = 0;
  bool have_c = true;  // c holds the constraints at it.x
  int iter = 0;
  for (;; ++iter) {
    te = Clock::now();
    if (!have_c) I.constraints(it.x, &c);
    f = I.objective(it.x);
    I.gradient(it.x, &grad);
    if (iter > 0) I.jacobian(it.x, fj);
    I.hessian(it.x, it.y, fj);
    profile_.evaluate_s += since(te);
    have_c = true;
    if (!std::isfinite(f) || !c.allFinite() || !grad.allFinite()) {
      outcome = Outcome::kFailed;
      why = "function values not finite";
      break;
    }
    keepIfBest(it.x, c, f);
    if (iter == 0) {
      mu_max = std::min(kMuMax, std::max(mu, kMuMaxFactor * avgCompl()));
      const double th0 = theta(c, it.s);
      theta_max = 1e4 * std::max(1.0, th0);
      theta_min = 1e-4 * std::max(1.0, th0);
    }
    // Optimality error at barrier mu (and at 0).
    I.jacT(it.y, &jty);
    double dual = 0.0, primal = 0.0, sum_mult = 0.0, sum_z = 0.0;
    double dual_unscaled = 0.0, primal_unscaled = 0.0;  // in the NLP's own units (as Ipopt reports its error)
    int n_mult = 0, n_z = 0, worst_dual = -1;
    for (int i = 0; i < n; ++i) {
      if (isFixed(i)) continue;
      const double di = std::abs(grad(i) + jty(i) - it.zl(i) + it.zu(i));
      if (di > dual) worst_dual = i;
      dual = std::max(dual, di);
      dual_unscaled = std::max(dual_unscaled, di * I.d(i));
      if (isL(i)) { sum_z += it.zl(i); ++n_z; }
      if (isU(i)) { sum_z += it.zu(i); ++n_z; }
    }
    for (int r = 0; r < m; ++r) {
      sum_mult += std::abs(it.y(r));
      ++n_mult;
      if (isIneq(r)) {
        dual = std::max(dual, std::abs(-it.y(r) - it.vl(r) + it.vu(r)));
        primal = std::max(primal, std::abs(c(r) - it.s(r)));
        primal_unscaled = std::max(primal_unscaled, std::abs(c(r) - it.s(r)) / I.g(r));
        if (isSL(r)) { sum_z += it.vl(r); ++n_z; }
        if (isSU(r)) { sum_z += it.vu(r); ++n_z; }
      } else {
        primal = std::max(primal, std::abs(c(r)));
        primal_unscaled = std::max(primal_unscaled, std::abs(c(r)) / I.g(r));
      }
    }
    const double s_d = std::max(kSMax, (sum_mult + sum_z) / std::max(1, n_mult + n_z)) / kSMax;
    const double s_c = std::max(kSMax, sum_z / std::max(1, n_z)) / kSMax;
    auto complErr = [&](double mu_) {
      double e = 0.0;
      for (int i = 0; i < n; ++i) {
        if (isL(i)) e = std::max(e, std::abs(sl(it.x, i) * it.zl(i) - mu_));
        if (isU(i)) e = std::max(e, std::abs(su(it.x, i) * it.zu(i) - mu_));
      }
      for (int r = 0; r < m; ++r) {
        if (isSL(r)) e = std::max(e, std::abs(tl(it.s, r) * it.vl(r) - mu_));
        if (isSU(r)) e = std::max(e, std::abs(tu(it.s, r) * it.vu(r) - mu_));
      }
      return e;
    };
    const double err0 = std::max({dual / s_d, primal, complErr(0.0) / s_c});
    final_error = std::max({dual_unscaled, primal_unscaled, complErr(0.0)});
    const double viol = I.unscaledViolation(c);
    if (verbose > 0) {
      int worst = 0;
      double wv = -1.0;
      for (int r = 0; r < m; ++r) {
        const double v = std::abs(isIneq(r) ? c(r) - it.s(r) : c(r));
        if (v > wv) { wv = v; worst = r; }
      }
      std::printf("[structured] it %3d  f %.8e  inf_pr %.2e (row %d)  inf_du %.2e (variable %d)  mu %.1e  delta %.1e\n",
                  iter, f, primal, worst, dual, worst_dual, mu, delta_last);
    }
    if (err0 <= tol && viol <= set.constraint_tolerance) {
      outcome = Outcome::kConverged;
      break;
    }
    if (iter >= set.max_iterations) {
      outcome = Outcome::kMaxIter;
      break;
    }
    if (cancel != nullptr && cancel->load()) {
      outcome = Outcome::kCancelled;
      break;
    }
    if (budget.expired()) {
      outcome = Outcome::kTimeout;
      break;
    }
    // Barrier parameter. Adaptive (free mode): mu is chosen after the factorisation by Mehrotra's
    // probing (below). Globalisation: a free-mode iterate has to reduce the overall error err0 below
    // kKappaRed times the largest of the last kRefs free-mode errors; otherwise the method goes to
    // the fixed mode, the monotone Fiacco-McCormick strategy from kMonotoneInit times the average
    // complementarity, and returns to the free mode when that barrier problem is solved or the
    // error has dropped below the reference. Monotone strategy (settings): Fiacco-McCormick only.
    if (adaptive && free_mode) {
      if (iter > 0 && err0 > kKappaRed * refMax()) {
        free_mode = false;
        mu = std::min(mu_max, std::max(mu_min, kMonotoneInit * avgCompl()));
        filter.clear();
      } else {
        pushRef(err0);
      }
    } else if (adaptive) {
      const bool solved = std::max({dual / s_d, primal, complErr(mu) / s_c}) <= kKappaEps * mu;
      if (solved || err0 <= kKappaRed * refMax()) {
        free_mode = true;
        refs.clear();
        pushRef(err0);
      }
    } else {
      while (mu > mu_min && std::max({dual / s_d, primal, complErr(mu) / s_c}) <= kKappaEps * mu) {
        mu = std::max(mu_min, std::min(kKappaMu * mu, std::pow(mu, kThetaMu)));
        filter.clear();
      }
    }
    if (!free_mode || !adaptive) ++profile_.monotone_iterations;

    // Newton system. Its matrix does not depend on mu and its right-hand side is affine in mu: the
    // step is d0 + mu dmu (d0: the affine-scaling step, mu = 0; dmu: the centring direction).
    // The barrier's gradient per unit mu and its primal-dual curvature for one bounded quantity (a
    // variable or a slack): distances dl, du to its lower and upper bound and their multipliers zl, zu.
    auto barrierTerms = [&](bool lo, bool up, double dl, double du, double zl, double zu, double* g, double* sig) {
      *sig = 0.0;
      *g = 0.0;
      if (lo) {
        *g -= 1.0 / dl - (up ? 0.0 : kKappaD);
        *sig += zl / dl;
      }
      if (up) {
        *g += 1.0 / du - (lo ? 0.0 : kKappaD);
        *sig += zu / du;
      }
    };
    for (int i = 0; i < n; ++i) {
      if (isFixed(i)) {
        sigx(i) = 0.0;
        bgx(i) = 0.0;
        continue;
      }
      barrierTerms(isL(i), isU(i), sl(it.x, i), su(it.x, i), it.zl(i), it.zu(i), &bgx(i), &sigx(i));
    }
    for (int r = 0; r < m; ++r) {
      barrierTerms(isSL(r), isSU(r), tl(it.s, r), tu(it.s, r), it.vl(r), it.vu(r), &bgs(r), &sigs(r));
    }
    for (int i = 0; i < n; ++i) {
      rx0(i) = isFixed(i) ? 0.0 : -(grad(i) + jty(i));
      rxmu(i) = isFixed(i) ? 0.0 : -bgx(i);
    }
    for (int r = 0; r < m; ++r) {
      rs0(r) = isIneq(r) ? it.y(r) : 0.0;
      rsmu(r) = isIneq(r) ? -bgs(r) : 0.0;
      rE(r) = isIneq(r) ? 0.0 : -c(r);
      rI(r) = isIneq(r) ? -(c(r) - it.s(r)) : 0.0;
    }
    // Inertia correction. When the last iteration needed delta_w, the first trial is the decreased
    // one rather than 0 (which then fails nearly always): measured with Ipopt's 1/3 decrease, cold
    // solves 36 -> 34 iterations median and 2.38 -> 1.44 factorisations per iteration, warm 8 -> 9
    // and 1.41 -> 1.09, overlap 13 -> 13 and 1.37 -> 1.12.
    // Once the decreased delta_w would be negligible (below kDeltaWRestart), the next iteration
    // tries 0 again and a later need starts afresh at kDeltaW0, as in a first correction; else
    // delta_w would decay to kDeltaWMin and a later need would climb back from there by 8x steps.
    if (last_needed && kKappaWMinus * delta_last < kDeltaWRestart) {
      last_needed = false;
      delta_last = 0.0;
    }
    double delta = last_needed ? std::max(kDeltaWMin, kKappaWMinus * delta_last) : 0.0;
    bool factored = false;
    // delta_w on the states, inputs and Fisher entries only when the separating directions' blocks
    // are positive definite by themselves (their barrier terms; the usual case): a delta there
    // would swamp the barrier's weak curvature for obstacles far away (measured: warm solves of
    // 60-215 iterations crawling in n with delta_w = 2e-3 on every variable, as Ipopt adds it).
    // Otherwise on every variable, as Ipopt does.
    bool damp_all = false;
    const double prox = adaptive ? std::min(kNormalProximal, kNormalProximalPerMu * mu) : kNormalProximal;
    for (int trial = 0; trial < 200; ++trial) {
      auto ta = Clock::now();
      auto assembleWith = [&]() {
        for (int i = 0; i < n; ++i) {
          diagx(i) = isFixed(i) ? 0.0 : sigx(i) + (damp_all || I.damped[static_cast<size_t>(i)] ? delta : 0.0);
          if (I.undamped[static_cast<size_t>(i)]) diagx(i) += prox;
        }
        for (int r = 0; r < m; ++r) diags(r) = isIneq(r) ? sigs(r) : 0.0;
        I.kkt->assemble(I.hv.data(), I.jv.data(), diagx, diags);
      };
      assembleWith();
      if (trial == 0 && I.has_undamped) {
        // The separating directions' blocks do not depend on delta_w; when they are not definite,
        // a first trial with delta_w > 0 (the decreased one) goes on every variable, as later ones.
        damp_all = !I.kkt->definiteOn(I.undamped);
        if (damp_all && delta > 0.0) assembleWith();
      }
      profile_.assemble_s += since(ta);
      ta = Clock::now();
      const bool ok = I.kkt->factor();
      profile_.factor_s += since(ta);
      ++profile_.factorizations;
      if (ok) {
        factored = true;
        break;
      }
      if (delta == 0.0) {
        delta = delta_last == 0.0 ? kDeltaW0 : std::max(kDeltaWMin, kKappaWMinus * delta_last);
      } else {
        delta *= delta_last == 0.0 ? kKappaWPlusBar : kKappaWPlus;
      }
      if (delta > kDeltaWMax) break;
    }
    if (!factored) {
      outcome = Outcome::kFailed;
      why = "no inertia correction made the Newton system solvable";
      break;
    }
    if (delta > 0.0) delta_last = delta;
    last_needed = delta > 0.0;
    // Free mode: the affine-scaling step and the centring direction, mu from the probing, the step
    // their combination. Otherwise mu is known: one solve.
    const bool probe = adaptive && free_mode;
    if (probe) {
      solveFull(rx0, rs0, rE, rI, &dx0, &ds0, &dy0);
      solveFull(rxmu, rsmu, zero_m, zero_m, &dxmu, &dsmu, &dymu);
      const double mu_new = probeMu();
      if (mu_new != mu) filter.clear();
      mu = mu_new;
      dx = dx0 + mu * dxmu;
      ds = ds0 + mu * dsmu;
      dy = dy0 + mu * dymu;
    }
    const double tau = std::max(kTauMin, 1.0 - mu);
    rx = rx0 + mu * rxmu;
    rs = rs0 + mu * rsmu;
    if (!probe) solveFull(rx, rs, rE, rI, &dx, &ds, &dy);
    if (!dx.allFinite() || !dy.allFinite()) {
      outcome = Outcome::kFailed;
      why = "Newton step not finite";
      break;
    }
    const Eigen::VectorXd gphi_x = grad + mu * bgx;
    const Eigen::VectorXd gphi_s = mu * bgs;
    auto boundDuals = [&](const Eigen::VectorXd& dx_, const Eigen::VectorXd& ds_) {
      dzl.setZero(n);
      dzu.setZero(n);
      dvl.setZero(m);
      dvu.setZero(m);
      for (int i = 0; i < n; ++i) {
        if (isL(i)) dzl(i) = mu / sl(it.x, i) - it.zl(i) - it.zl(i) / sl(it.x, i) * dx_(i);
        if (isU(i)) dzu(i) = mu / su(it.x, i) - it.zu(i) + it.zu(i) / su(it.x, i) * dx_(i);
      }
      for (int r = 0; r < m; ++r) {
        if (isSL(r)) dvl(r) = mu / tl(it.s, r) - it.vl(r) - it.vl(r) / tl(it.s, r) * ds_(r);
        if (isSU(r)) dvu(r) = mu / tu(it.s, r) - it.vu(r) + it.vu(r) / tu(it.s, r) * ds_(r);
      }
    };
    auto primalStepMax = [&](const Eigen::VectorXd& dx_, const Eigen::VectorXd& ds_) {
      double a = 1.0;
      for (int i = 0; i < n; ++i) {
        if (isL(i) && dx_(i) < 0.0) a = std::min(a, -tau * sl(it.x, i) / dx_(i));
        if (isU(i) && dx_(i) > 0.0) a = std::min(a, tau * su(it.x, i) / dx_(i));
      }
      for (int r = 0; r < m; ++r) {
        if (isSL(r) && ds_(r) < 0.0) a = std::min(a, -tau * tl(it.s, r) / ds_(r));
        if (isSU(r) && ds_(r) > 0.0) a = std::min(a, tau * tu(it.s, r) / ds_(r));
      }
      return a;
    };
    auto dualStepMax = [&]() {
      double a = 1.0;
      auto lim = [&](const Eigen::VectorXd& z, const Eigen::VectorXd& dz) {
        for (int i = 0; i < z.size(); ++i) {
          if (dz(i) < 0.0 && z(i) > 0.0) a = std::min(a, -tau * z(i) / dz(i));
        }
      };
      lim(it.zl, dzl);
      lim(it.zu, dzu);
      lim(it.vl, dvl);
      lim(it.vu, dvu);
      return a;
    };
    boundDuals(dx, ds);
    const double alpha_max = primalStepMax(dx, ds);

    // Filter line search (with second-order corrections).
    const auto tls = Clock::now();
    const double th = theta(c, it.s);
    const double phi = barrier(f, it.x, it.s);
    const double gphid = gphi_x.dot(dx) + gphi_s.dot(ds);
    double alpha_min = kGammaAlpha * kGammaTheta;
    if (gphid < 0.0) {
      alpha_min = kGammaAlpha * std::min(kGammaTheta, kGammaPhi * th / -gphid);
      if (th <= theta_min) alpha_min = std::min(alpha_min, kGammaAlpha * kDelta * std::pow(th, kSTheta) / std::pow(-gphid, kSPhi));
    }
    auto acceptable = [&](double th_t, double phi_t, double alpha, bool* ftype) {
      if (!std::isfinite(phi_t) || !std::isfinite(th_t) || th_t > theta_max) return false;
      for (const auto& e : filter) {
        if (!(th_t < e.theta || phi_t < e.phi)) return false;
      }
      const bool switching = gphid < 0.0 && alpha * std::pow(-gphid, kSPhi) > kDelta * std::pow(th, kSTheta);
      if (switching && th <= theta_min) {
        *ftype = true;
        return phi_t <= phi + kEta * alpha * gphid;
      }
      *ftype = false;
      return th_t <= (1.0 - kGammaTheta) * th || phi_t <= phi - kGammaPhi * th;
    };
    Eigen::VectorXd xt, st, ct;
    double ft = 0.0;
    bool accepted = false, ftype = false, use_soc = false;
    double alpha = alpha_max;
    Eigen::VectorXd sdx, sds, sdy;
    double alpha_soc = 0.0;
    // A step too small to matter is taken whole (Ipopt's tiny-step rule).
    double rel_step = 0.0;
    for (int i = 0; i < n; ++i) rel_step = std::max(rel_step, std::abs(dx(i)) / (1.0 + std::abs(it.x(i))));
    const bool tiny = rel_step < 10.0 * std::numeric_limits<double>::epsilon() && th < 1e-8;
    // Constraints and objective at a trial point, its Fisher entries projected onto their rows.
    auto evaluateTrial = [&]() {
      I.constraints(xt, &ct);
      I.projectFisher(it.x, tau, &xt, &ct);
      ft = I.objective(xt);
    };
    for (int ls = 0; ; ++ls) {
      xt = it.x + alpha * dx;
      st = it.s + alpha * ds;
      evaluateTrial();
      const double th_t = theta(ct, st);
      const double phi_t = barrier(ft, xt, st);
      if (tiny || acceptable(th_t, phi_t, alpha, &ftype)) {
        accepted = true;
        break;
      }
      if (ls == 0 && th_t >= th) {
        // Second-order corrections on the constraints.
        Eigen::VectorXd csoc(m);
        for (int r = 0; r < m; ++r) csoc(r) = alpha * (isIneq(r) ? c(r) - it.s(r) : c(r));
        double th_old = th, th_soc = th_t;
        Eigen::VectorXd ctt = ct, stt = st;
        for (int p = 0; p < kMaxSoc && th_soc < th_old * 10.0; ++p) {
          const double a_prev = p == 0 ? 1.0 : alpha_soc;  // c_soc = alpha_soc c_soc + c(trial)
          for (int r = 0; r < m; ++r) csoc(r) = a_prev * csoc(r) + (isIneq(r) ? ctt(r) - stt(r) : ctt(r));
          Eigen::VectorXd rE2 = Eigen::VectorXd::Zero(m), rI2 = Eigen::VectorXd::Zero(m);
          for (int r = 0; r < m; ++r) (isIneq(r) ? rI2 : rE2)(r) = -csoc(r);
          solveFull(rx, rs, rE2, rI2, &sdx, &sds, &sdy);
          ++profile_.second_order_corrections;
          alpha_soc = primalStepMax(sdx, sds);
          xt = it.x + alpha_soc * sdx;
          st = it.s + alpha_soc * sds;
          evaluateTrial();
          const double th_s = theta(ct, st);
          const double phi_s = barrier(ft, xt, st);
          if (acceptable(th_s, phi_s, alpha, &ftype)) {
            accepted = true;
            use_soc = true;
            break;
          }
          if (th_s > kKappaSoc * th_old) break;
          th_old = th_soc;
          th_soc = th_s;
          ctt = ct;
          stt = st;
        }
        if (accepted) break;
      }
      alpha *= 0.5;
      if (alpha < alpha_min) break;
    }
    if (!accepted) {
      // No restoration phase: take a short step and start a new filter (counted).
      ++profile_.forced_steps;
      if (++consecutive_forced > 5) {
        outcome = Outcome::kFailed;
        why = "line search failed repeatedly";
        profile_.line_search_s += since(tls);
        break;
      }
      alpha = std::max(alpha, alpha_min);
      xt = it.x + alpha * dx;
      st = it.s + alpha * ds;
      evaluateTrial();
      filter.clear();
    } else {
      consecutive_forced = 0;
    }
    profile_.line_search_s += since(tls);
    if (verbose > 1) {
      int ix, is;
      dx.cwiseAbs().maxCoeff(&ix);
      ds.cwiseAbs().maxCoeff(&is);
      std::printf("    alpha_max %.3e alpha %.3e soc %d accepted %d ftype %d |dx| %.2e (%d: x %.3e) |ds| %.2e (%d: s %.3e, c %.3e)\n",
                  alpha_max, alpha, use_soc ? 1 : 0, accepted ? 1 : 0, ftype ? 1 : 0, dx.cwiseAbs().maxCoeff(), ix,
                  it.x(ix), ds.cwiseAbs().maxCoeff(), is, it.s(is), c(is));
    }
    if (accepted && !ftype) filter.push_back({(1.0 - kGammaTheta) * th, phi - kGammaPhi * th});
    // Accept the step.
    double alpha_y = alpha;
    if (use_soc) {
      dx = sdx;
      ds = sds;
      dy = sdy;
      boundDuals(dx, ds);
      alpha_y = alpha_soc;
    }
    const double alpha_z = dualStepMax();
    it.x = xt;
    it.s = st;
    c = ct;
    it.y += alpha_y * dy;
    it.zl += alpha_z * dzl;
    it.zu += alpha_z * dzu;
    it.vl += alpha_z * dvl;
    it.vu += alpha_z * dvu;
    // Keep the bound multipliers within kappa_sigma of mu / slack.
    for (int i = 0; i < n; ++i) {
      if (isL(i)) it.zl(i) = std::max(std::min(it.zl(i), kKappaSigma * mu / sl(it.x, i)), mu / (kKappaSigma * sl(it.x, i)));
      if (isU(i)) it.zu(i) = std::max(std::min(it.zu(i), kKappaSigma * mu / su(it.x, i)), mu / (kKappaSigma * su(it.x, i)));
    }
    for (int r = 0; r < m; ++r) {
      if (isSL(r)) it.vl(r) = std::max(std::min(it.vl(r), kKappaSigma * mu / tl(it.s, r)), mu / (kKappaSigma * tl(it.s, r)));
      if (isSU(r)) it.vu(r) = std::max(std::min(it.vu(r), kKappaSigma * mu / tu(it.s, r)), mu / (kKappaSigma * tu(it.s, r)));
    }
  }
  profile_.iterations = iter;
  res.iterations = iter;

  // Final point (unscaled) and its multipliers.
  PrimalDual fin;
  fin.w = I.unscaled(it.x);
  fin.lambda = it.y.cwiseProduct(I.g);
  fin.zl = it.zl.cwiseProduct(I.d);
  fin.zu = it.zu.cwiseProduct(I.d);
  {
    // Fixed variables: the bound multipliers that close the stationarity (as Ipopt reports them).
    I.gradient(it.x, &grad);
    Eigen::VectorXd gl = grad;
    for (size_t k = 0; k < I.jv.size(); ++k) gl(I.jc[k]) += I.jv[k] * it.y(I.jr[k]);
    for (int i = 0; i < n; ++i) {
      if (!isFixed(i)) continue;
      const double gi = gl(i);
      fin.zl(i) = std::max(gi, 0.0) * I.d(i);
      fin.zu(i) = std::max(-gi, 0.0) * I.d(i);
    }
  }
  fin.has_multipliers = true;
  const bool finite = fin.w.allFinite() && fin.lambda.allFinite();
  res.finalized = finite && iter > 0;
  if (res.finalized) res.final_point = fin;
  res.kkt_error = final_error;
  const bool timeout = outcome == Outcome::kTimeout;
  if (outcome == Outcome::kCancelled) {
    res.status = PlanStatus::kCancelled;
  } else if (outcome == Outcome::kConverged && finite) {
    res.status = PlanStatus::kSolved;
    res.plan = fin.w;
  } else if (best_feasible) {
    res.status = timeout ? PlanStatus::kTimeoutFeasible : PlanStatus::kFailedFeasible;
    res.plan = best_w;
  } else {
    res.status = timeout ? PlanStatus::kTimeoutNoFeasible : PlanStatus::kFailedNoFeasible;
  }
  const char* names[] = {"converged", "maximum iterations", "time budget", "cancelled", "failed"};
  res.message = std::string("structured solver: ") + names[static_cast<int>(outcome)] +
                (why.empty() ? std::string() : ": " + why) + " after " + std::to_string(iter) + " iterations";
  profile_.total_s = since(t_begin);
  return res;
}

}  // namespace local_planner
}  // namespace rattle
