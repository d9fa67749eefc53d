// Benchmark of the tube MPC: the control step, the mRPI, the tube update, and the QP solver choice
// (the active-set box-QP solver against Ipopt on the same QPs). Writes results/bench/tube_mpc.json.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "rattle/test_support/bench_json.h"
#include "rattle/model/rigid_body.h"
#include "rattle/tube_mpc/plan.h"
#include "rattle/tube_mpc/tube_mpc.h"

#ifdef RATTLE_HAVE_IPOPT
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#endif

using namespace rattle::tube_mpc;
using rattle::test_support::BenchEntries;
using rattle::model::TransState;
using rattle::model::Vec3;
using Clock = std::chrono::steady_clock;

namespace {

double elapsedUs(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

struct QpCase {
  MatN H;
  VecN g, lb, ub;
  VecN v_active_set;
};

#ifdef RATTLE_HAVE_IPOPT
// The same box QP as an Ipopt TNLP (dense lower-triangle Hessian, no constraints).
class BoxQpNlp : public Ipopt::TNLP {
 public:
  explicit BoxQpNlp(const QpCase& c) : c_(c), n_(static_cast<int>(c.g.size())), x_(c.g.size()) {}
  const VecN& solution() const { return x_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = n_;
    m = 0;
    nnz_jac = 0;
    nnz_h = n_ * (n_ + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index, Ipopt::Number*,
                       Ipopt::Number*) override {
    for (int i = 0; i < n; ++i) {
      xl[i] = c_.lb(i);
      xu[i] = c_.ub(i);
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    for (int i = 0; i < n; ++i) x[i] = 0.5 * (c_.lb(i) + c_.ub(i));
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    Eigen::Map<const Eigen::VectorXd> v(x, n);
    f = 0.5 * v.dot(Eigen::MatrixXd(c_.H) * v) + Eigen::VectorXd(c_.g).dot(v);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* gr) override {
    Eigen::Map<const Eigen::VectorXd> v(x, n);
    Eigen::Map<Eigen::VectorXd>(gr, n) = Eigen::MatrixXd(c_.H) * v + Eigen::VectorXd(c_.g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override { return true; }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index*, Ipopt::Index*,
                  Ipopt::Number*) override {
    return true;
  }
  bool eval_h(Ipopt::Index n, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index, const Ipopt::Number*,
              bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    int k = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= i; ++j, ++k) {
        if (values) {
          values[k] = obj_factor * c_.H(i, j);
        } else {
          iRow[k] = i;
          jCol[k] = j;
        }
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    for (int i = 0; i < n; ++i) x_(i) = x[i];
  }
  Ipopt::SolverReturn status_{Ipopt::UNASSIGNED};

 private:
  const QpCase& c_;
  int n_;
  VecN x_;
};
#endif

// Times the active-set solver (cold start, as Ipopt) and Ipopt on the same QPs.
void timeSolvers(std::vector<QpCase>& qps, const std::string& suffix, BenchEntries* entries) {
  std::vector<double> as_us;
  int active_total = 0;
  for (auto& c : qps) {
    const auto t0 = Clock::now();
    VecN v = -c.H.llt().solve(c.g);
    const QpResult r = solveBoxQp(c.H, c.g, c.lb, c.ub, v, 200);
    as_us.push_back(elapsedUs(t0));
    active_total += r.active;
    c.v_active_set = v;
  }
  (*entries)["tube_mpc/qp_active_set" + suffix] = {
      {"median_us", rattle::test_support::percentile(as_us, 50)},
      {"p99_us", rattle::test_support::percentile(as_us, 99)},
      {"qps", static_cast<double>(qps.size())},
      {"mean_active_bounds", static_cast<double>(active_total) / qps.size()}};
#ifdef RATTLE_HAVE_IPOPT
  std::vector<double> ip_us;
  double max_diff = 0.0;
  int ip_fail = 0;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("mehrotra_algorithm", "yes");
  app->Options()->SetNumericValue("tol", 1e-10);
  app->Initialize();
  for (const auto& c : qps) {
    Ipopt::SmartPtr<BoxQpNlp> nlp = new BoxQpNlp(c);
    const auto t0 = Clock::now();
    const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
    ip_us.push_back(elapsedUs(t0));
    if (st != Ipopt::Solve_Succeeded && st != Ipopt::Solved_To_Acceptable_Level) ++ip_fail;
    max_diff = std::max(max_diff, (nlp->solution() - c.v_active_set).cwiseAbs().maxCoeff());
  }
  (*entries)["tube_mpc/qp_ipopt" + suffix] = {{"median_us", rattle::test_support::percentile(ip_us, 50)},
                                              {"p99_us", rattle::test_support::percentile(ip_us, 99)},
                                              {"failures", static_cast<double>(ip_fail)},
                                              {"max_solution_diff_N", max_diff}};
#endif
}

Plan slalomPlan(double t0, double duration) {
  // Back and forth between A and B of the ISS scenario (period 120 s) with a lateral weave; the
  // force is m a, well inside the limits, as a local plan would be.
  Plan p;
  const double m = 9.583788668, w = 2.0 * M_PI / 120.0;
  const Vec3 A(10.8, -9.6, 4.8), d(0.0, 1.85, 0.4);
  for (int i = 0; 0.3 * i <= duration; ++i) {
    const double t = 0.3 * i;
    PlanPoint q;
    q.t_s = t0 + t;
    q.r_world = A + 0.5 * (1.0 - std::cos(w * t)) * d + Vec3(0.05 * std::sin(0.2 * t), 0, 0);
    q.v_world = 0.5 * w * std::sin(w * t) * d + Vec3(0.01 * std::cos(0.2 * t), 0, 0);
    q.force_world = m * (0.5 * w * w * std::cos(w * t) * d + Vec3(-0.002 * std::sin(0.2 * t), 0, 0));
    p.points.push_back(q);
  }
  return p;
}

}  // namespace

int main() {
  const std::string config = std::string(RATTLE_SOURCE_DIR) + "/config/tube_mpc.yaml";
  const TubeMpcSettings s = TubeMpcSettings::load(config);
  const Vec3 F = worldForceLimit(s, Vec3::Constant(0.15));
  const double m_true = 9.583788668;
  BenchEntries entries;

  // --- control step: closed loop along a plan, estimate updates at the tube's rate ---
  {
    TubeMpc mpc(s, F);
    mpc.offerEstimate(0.0, 9.9, 0.5 * 0.5);
    const Plan plan = slalomPlan(0.0, 1100.0);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    TransState x = TransState::Zero();
    x.head<3>() = plan.points.front().r_world + Vec3(0.01, -0.01, 0.005);
    std::vector<double> step_ms;
    Reference ref;
    double sigma = 0.5;
    const int steps = 5000;
    std::vector<QpCase> qps;
    for (int k = 0; k < steps; ++k) {
      const double t = k * s.dt_s;
      if (k % 25 == 0 && k > 0) {  // every 5 s a new estimate (the tube is recomputed)
        sigma = std::max(0.05, 0.8 * sigma);
        mpc.offerEstimate(t, 9.9 - (9.9 - m_true) * (1.0 - sigma), sigma * sigma);
      }
      const auto t0 = Clock::now();
      fillReference(plan, t, s.dt_s, s.horizon_steps, &ref);
      const StepResult r = mpc.step(t, x, ref);
      step_ms.push_back(1e-3 * elapsedUs(t0));
      if (k % 50 == 0) {
        // Keep the QP of axis y of this step for the solver comparison below.
        QpCase c;
        c.H = mpc.model().H;
        axisGradient(mpc.model(), 1, Eigen::Vector2d(r.z0_world(1), r.z0_world(4)), ref, &c.g);
        c.lb = VecN::Constant(s.horizon_steps, -mpc.model().axis[1].tightened_force_max_N);
        c.ub = -c.lb;
        qps.push_back(c);
      }
      Vec3 noise;
      for (int a = 0; a < 3; ++a) noise(a) = s.force_floor_N(a) * uni(rng);
      x = rattle::model::DoubleIntegrator::step(x, r.force_world + noise, m_true, s.dt_s);
    }
    entries["tube_mpc/step"] = {{"median_ms", rattle::test_support::percentile(step_ms, 50)},
                                {"p99_ms", rattle::test_support::percentile(step_ms, 99)},
                                {"max_ms", rattle::test_support::percentile(step_ms, 100)},
                                {"steps", static_cast<double>(steps)},
                                {"recentres", static_cast<double>(mpc.recentreCount())},
                                {"tube_updates", static_cast<double>(mpc.tubeUpdates())}};

    // QPs with active bounds: the same model, nominal states 2 - 50 mm off the reference.
    std::vector<QpCase> saturated;
    {
      std::mt19937 rng2(2);
      std::uniform_real_distribution<double> off(0.002, 0.05);
      for (int i = 0; i < 100; ++i) {
        QpCase c = qps[i % qps.size()];
        const Reference hold = Reference::hold(Vec3::Zero(), s.horizon_steps);
        axisGradient(mpc.model(), 1, Eigen::Vector2d(off(rng2) * (i % 2 ? 1 : -1), 0.0), hold, &c.g);
        saturated.push_back(c);
      }
    }
    timeSolvers(qps, "", &entries);
    timeSolvers(saturated, "_saturated", &entries);
  }

  // --- mRPI: LQR gain given, Algorithm 1 for three axes with the input tightening ---
  {
    const TubeModel m = buildTubeModel(s, F, m_true, 0.5);
    std::vector<double> us;
    double sink = 0.0;
    for (int rep = 0; rep < 2000; ++rep) {
      const auto t0 = Clock::now();
      for (int a = 0; a < 3; ++a) {
        const AxisTube& t = m.axis[a];
        const auto r = computeMrpiBox<2>(m.A + m.B * t.lqr.K, t.w_half, s.mrpi_epsilon, t.lqr.K);
        sink += r.input_support;
      }
      us.push_back(elapsedUs(t0));
    }
    entries["tube_mpc/mrpi"] = {{"median_us", rattle::test_support::percentile(us, 50)},
                                {"p99_us", rattle::test_support::percentile(us, 99)},
                                {"s", static_cast<double>(m.axis[0].mrpi.s)},
                                {"alpha", m.axis[0].mrpi.alpha},
                                {"checksum", sink > 0 ? 1.0 : 0.0}};
    std::vector<double> upd;
    for (int rep = 0; rep < 300; ++rep) {
      const auto t0 = Clock::now();
      const TubeModel mm = buildTubeModel(s, F, m_true, 0.5 - rep * 1e-3);
      upd.push_back(elapsedUs(t0));
      sink += mm.axis[0].tightening_N;
    }
    entries["tube_mpc/tube_update"] = {{"median_us", rattle::test_support::percentile(upd, 50)},
                                       {"p99_us", rattle::test_support::percentile(upd, 99)}};
  }

  // --- tube size against the mass uncertainty ---
  // Default (inscribed world box) and, for comparison, the body box used directly as world box.
  TubeMpcSettings s_body = s;
  s_body.world_force_limit = WorldForceLimit::kBodyBox;
  for (const bool body_box : {false, true})
    for (double sigma : {0.5, 0.2, 0.05}) {
      const TubeModel m = buildTubeModel(body_box ? s_body : s,
                                         worldForceLimit(body_box ? s_body : s, Vec3::Constant(0.15)), m_true, sigma);
      char name[80];
      std::snprintf(name, sizeof(name), "tube_mpc/tube_sigma_%.2f_kg%s", sigma, body_box ? "_body_box" : "");
      auto& e = entries[name];
      e["status_ok"] = m.status == TubeUpdateStatus::kOk ? 1.0 : 0.0;
      e["force_max_N"] = m.axis[0].force_max_N;
      for (int a = 0; a < 3; ++a) {
        const std::string ax(1, "xyz"[a]);
        e["tightening_" + ax + "_N"] = m.axis[a].tightening_N;
      }
      e["tightened_force_max_N"] = m.axis[0].tightened_force_max_N;
      e["z_position_halfwidth_m"] = m.axis[0].mrpi.extent(0);
      e["z_velocity_halfwidth_mps"] = m.axis[0].mrpi.extent(1);
      e["w_position_m"] = m.axis[0].w_half(0);
      e["w_velocity_mps"] = m.axis[0].w_half(1);
      e["s"] = m.axis[0].mrpi.s;
      e["alpha"] = m.axis[0].mrpi.alpha;
    }

  for (const auto& e : entries) {
    std::printf("%-34s", e.first.c_str());
    for (const auto& kv : e.second) std::printf(" %s=%.4g", kv.first.c_str(), kv.second);
    std::printf("\n");
  }
  if (!rattle::test_support::writeBenchJson(entries, "tube_mpc")) {
    std::fprintf(stderr, "cannot write results/bench/tube_mpc.json\n");
    return 1;
  }
  return 0;
}
