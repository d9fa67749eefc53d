// The structured solver: its Newton-system solve and inertia against a dense factorisation of the
// same KKT matrix, and its optimum against Ipopt's on the ISS problems (cold, warm, obstacles
// active, information term on and off).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "iss_segment.h"
#include "rattle/local_planner/initial_guess.h"
#include "rattle/local_planner/nlp_builder.h"
#include "rattle/local_planner/start_aware.h"
#include "rattle/local_planner/stage_kkt.h"
#include "rattle/local_planner/structured_solver.h"
#include "rattle/model/rigid_body.h"

using namespace rattle;
using namespace rattle::local_planner;

namespace {

class StructuredTest : public ::testing::Test {
 protected:
  void SetUp() override {
    settings = LocalPlannerSettings::load(iss::sourcePath("config/local_planner.yaml"),
                                          model::RobotDescription::load(iss::sourcePath("config/astrobee.yaml")));
    settings.wall_time_budget_s = 1e6;  // iterations, not time, bound the solves here
    scenario = model::Scenario::load(iss::sourcePath("config/scenarios/iss_two_walls.yaml"));
    reference = iss::issReference(scenario);
  }
  LocalPlannerSettings settings;
  model::Scenario scenario;
  ReferenceTrajectory reference;
};

/// The KKT matrix of StageKkt built densely on the free variables and the equality rows.
struct DenseKkt {
  Eigen::MatrixXd K;
  std::vector<int> var, row;  // free variables, equality rows (in K's order)
};

DenseKkt denseKkt(const PlannerNlp& nlp, const std::vector<char>& fixed, const std::vector<char>& eq,
                  const std::vector<int>& jr, const std::vector<int>& jc, const std::vector<double>& jv,
                  const std::vector<int>& hr, const std::vector<int>& hc, const std::vector<double>& hv,
                  const Eigen::VectorXd& dx, const Eigen::VectorXd& ds) {
  const int n = nlp.numVariables(), m = nlp.numConstraints();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n), J = Eigen::MatrixXd::Zero(m, n);
  for (size_t i = 0; i < hv.size(); ++i) {
    H(hr[i], hc[i]) += hv[i];
    if (hr[i] != hc[i]) H(hc[i], hr[i]) += hv[i];
  }
  for (size_t i = 0; i < jv.size(); ++i) J(jr[i], jc[i]) += jv[i];
  H += dx.asDiagonal();
  for (int r = 0; r < m; ++r) {
    if (!eq[static_cast<size_t>(r)]) H += ds(r) * J.row(r).transpose() * J.row(r);
  }
  DenseKkt d;
  for (int i = 0; i < n; ++i) {
    if (!fixed[static_cast<size_t>(i)]) d.var.push_back(i);
  }
  for (int r = 0; r < m; ++r) {
    if (eq[static_cast<size_t>(r)]) d.row.push_back(r);
  }
  const int nf = static_cast<int>(d.var.size()), me = static_cast<int>(d.row.size());
  d.K = Eigen::MatrixXd::Zero(nf + me, nf + me);
  for (int a = 0; a < nf; ++a) {
    for (int b = 0; b < nf; ++b) d.K(a, b) = H(d.var[a], d.var[b]);
    for (int r = 0; r < me; ++r) d.K(nf + r, a) = d.K(a, nf + r) = J(d.row[r], d.var[a]);
  }
  return d;
}

}  // namespace

// The Riccati recursion with the Fisher border solves the same linear system as a dense LU, and
// its inertia verdict agrees with the dense matrix's eigenvalues (with and without the negative
// curvature that needs a correction).
TEST_F(StructuredTest, StageKktSolvesTheKktSystemAndDetectsItsInertia) {
  settings.horizon_steps = 6;
  LocalPlan out;
  PlanRequest req = iss::issRequest(scenario, reference, 30.0);
  out.gamma = Theta(50, 20, 20, 20);
  const PlanProblem problem = buildProblem(settings, iss::issMeasurementModel(scenario), req, &out);
  ASSERT_GT(problem.nlp.obstacles.size(), 0u);
  const PlannerNlp nlp(problem.nlp);
  const int n = nlp.numVariables(), m = nlp.numConstraints();
  std::vector<int> jr(static_cast<size_t>(nlp.jacobianNonzeros())), jc(jr.size()), hr(static_cast<size_t>(nlp.hessianNonzeros())), hc(hr.size());
  std::vector<double> jv(jr.size()), hv(hr.size());
  nlp.jacobian(nullptr, jr.data(), jc.data(), nullptr);
  nlp.hessian(nullptr, 0.0, nullptr, hr.data(), hc.data(), nullptr);
  Eigen::VectorXd lo(n), hi(n), gl(m), gu(m);
  nlp.variableBounds(lo.data(), hi.data());
  nlp.constraintBounds(gl.data(), gu.data());
  std::vector<char> fixed(static_cast<size_t>(n)), eq(static_cast<size_t>(m));
  for (int i = 0; i < n; ++i) fixed[static_cast<size_t>(i)] = lo(i) == hi(i);
  for (int r = 0; r < m; ++r) eq[static_cast<size_t>(r)] = gl(r) == gu(r);
  StageKkt kkt(nlp, fixed, eq, jr, jc, hr, hc);

  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0.0, 1.0);
  const PrimalDual start = initialGuess(nlp, nullptr, -1, problem.force_ball_n, req.world.obstacles);
  Eigen::VectorXd w = start.w;
  for (int i = 0; i < n; ++i) w(i) += 1e-3 * nd(rng);
  Eigen::VectorXd lambda(m);
  for (int r = 0; r < m; ++r) lambda(r) = 1e-2 * nd(rng);
  nlp.jacobian(w.data(), nullptr, nullptr, jv.data());
  int checked_true = 0, checked_false = 0;
  // The separating directions (stage-local: StageKkt eliminates them inside their stage first).
  std::vector<char> is_normal(static_cast<size_t>(n), 0);
  for (int i = nlp.normalIndex(1, 0); i < n; ++i) is_normal[static_cast<size_t>(i)] = 1;
  struct Shift {
    double all, normals;  // added to the diagonal of every variable, and of the directions on top
  };
  for (const Shift sh : {Shift{10.0, 0.0}, Shift{1e3, 0.0}, Shift{-50.0, 0.0}, Shift{1e-3, 0.0}, Shift{10.0, -1e3}}) {
    const double shift = sh.all;
    // The Lagrangian's Hessian at random multipliers plus a diagonal `shift` (negative: wrong
    // inertia); the last case is wrong on the directions' block alone.
    nlp.hessian(w.data(), 1.0, lambda.data(), nullptr, nullptr, hv.data());
    Eigen::VectorXd dx(n), ds(m);
    for (int i = 0; i < n; ++i) {
      dx(i) = fixed[static_cast<size_t>(i)] ? 0.0 : shift + std::abs(nd(rng)) + (is_normal[static_cast<size_t>(i)] ? sh.normals : 0.0);
    }
    for (int r = 0; r < m; ++r) ds(r) = eq[static_cast<size_t>(r)] ? 0.0 : std::abs(nd(rng));
    kkt.assemble(hv.data(), jv.data(), dx, ds);
    const bool ok = kkt.factor();
    const DenseKkt dense = denseKkt(nlp, fixed, eq, jr, jc, jv, hr, hc, hv, dx, ds);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(dense.K);
    int pos = 0, neg = 0;
    for (int i = 0; i < eig.eigenvalues().size(); ++i) (eig.eigenvalues()(i) > 0 ? pos : neg) += 1;
    const bool dense_ok = pos == static_cast<int>(dense.var.size()) && neg == static_cast<int>(dense.row.size());
    EXPECT_EQ(ok, dense_ok) << "shift " << shift << " (directions " << sh.normals << "): dense inertia (" << pos << ", " << neg << ")";
    (ok ? checked_true : checked_false) += 1;
    std::printf("shift %g (directions %g): structured %s, dense inertia (%d, %d) for (%zu, %zu)\n", shift, sh.normals, ok ? "right" : "wrong", pos, neg,
                dense.var.size(), dense.row.size());
    if (!ok) continue;
    Eigen::VectorXd rx = Eigen::VectorXd::Zero(n), ry = Eigen::VectorXd::Zero(m);
    for (int i : dense.var) rx(i) = nd(rng);
    for (int r : dense.row) ry(r) = nd(rng);
    Eigen::VectorXd sx, sy;
    kkt.solve(rx, ry, &sx, &sy);
    Eigen::VectorXd rhs(dense.K.rows());
    for (size_t a = 0; a < dense.var.size(); ++a) rhs(static_cast<int>(a)) = rx(dense.var[a]);
    for (size_t r = 0; r < dense.row.size(); ++r) rhs(static_cast<int>(dense.var.size() + r)) = ry(dense.row[r]);
    const Eigen::VectorXd ref = dense.K.fullPivLu().solve(rhs);
    double err = 0.0;
    for (size_t a = 0; a < dense.var.size(); ++a) err = std::max(err, std::abs(sx(dense.var[a]) - ref(static_cast<int>(a))));
    for (size_t r = 0; r < dense.row.size(); ++r) {
      err = std::max(err, std::abs(sy(dense.row[r]) - ref(static_cast<int>(dense.var.size() + r))));
    }
    EXPECT_LT(err, 1e-7 * std::max(1.0, ref.cwiseAbs().maxCoeff())) << "shift " << shift;
    for (int i = 0; i < n; ++i) {
      if (fixed[static_cast<size_t>(i)]) {
        EXPECT_EQ(sx(i), 0.0);
      }
    }
    // factor() again on the same assembled matrix: the same factorisation (nothing applied twice).
    ASSERT_TRUE(kkt.factor());
    Eigen::VectorXd sx2, sy2;
    kkt.solve(rx, ry, &sx2, &sy2);
    EXPECT_EQ((sx2 - sx).cwiseAbs().maxCoeff(), 0.0) << "shift " << shift;
    EXPECT_EQ((sy2 - sy).cwiseAbs().maxCoeff(), 0.0) << "shift " << shift;
  }
  EXPECT_GT(checked_true, 0);
  EXPECT_GT(checked_false, 0);
}

namespace {

struct Case {
  const char* name;
  double t0;
  bool information;
  bool obstacle_on_path;  ///< a sphere on the reference 8 s ahead, start at rest: the clearance rows become active
};

double minClearanceSlack(const LocalPlan& p, const PlanRequest& req) {
  double best = 1e9;
  for (size_t k = 1; k < p.x.size(); ++k) {
    for (const auto& ob : req.world.obstacles) {
      best = std::min(best, model::signedDistance(ob, p.x[k].segment<3>(model::kPos)) - req.world.robot_radius - p.required_clearance_m);
    }
  }
  return best;
}

}  // namespace

// Same optimum as Ipopt on the same problems, with both barrier strategies: cold from the prior,
// warm one step later, on a segment where the walls' clearance is active, with the information term
// on and off.
TEST_F(StructuredTest, SameOptimumAsIpopt) {
  settings.tolerance = 1e-8;  // both solvers converged tightly: the comparison is of optima, not of stopping points
  LocalPlannerSettings structured = settings;
  structured.solver = SolverMethod::kStructured;
  settings.solver = SolverMethod::kIpopt;
  const Case cases[] = {{"start, information on", 0.0, true, false},
                        {"start, information off", 0.0, false, false},
                        {"start, obstacle on the path, information on", 0.0, true, true},
                        {"start, obstacle on the path, information off", 0.0, false, true},
                        {"between the walls, information on", 30.0, true, false},
                        {"between the walls, information off", 30.0, false, false}};
  const BarrierStrategy barriers[] = {BarrierStrategy::kMonotone, BarrierStrategy::kAdaptive};
  int active = 0;
  for (const Case& cs : cases) {
    LocalPlanner ip(settings, iss::issMeasurementModel(scenario));
    // The structured solver with each barrier strategy.
    std::vector<std::unique_ptr<LocalPlanner>> st;
    for (const BarrierStrategy b : barriers) {
      LocalPlannerSettings sb = structured;
      sb.barrier = b;
      st.emplace_back(new LocalPlanner(sb, iss::issMeasurementModel(scenario)));
    }
    PlanRequest req = iss::issRequest(scenario, reference, cs.t0);
    if (cs.obstacle_on_path) {
      model::Ellipsoid e;
      e.id = "on_path";
      e.center_world = reference.sample(cs.t0 + 8.0).segment<3>(model::kPos);
      // From rest: a start moving towards it would have its first nodes' clearance relaxed (start_aware.h).
      req.x0.segment<3>(model::kVel).setZero();
      e.semi_axes = Vec3::Constant(0.1);
      req.world.obstacles.push_back(e);
    }
    if (!cs.information) {
      req.override_gamma = true;
      req.gamma = Theta::Zero();
    }
    for (int step = 0; step < 2; ++step) {
      const LocalPlan a = ip.plan(req);
      ASSERT_EQ(a.status, PlanStatus::kSolved) << cs.name << " step " << step << ": " << a.message;
      for (size_t si = 0; si < st.size(); ++si) {
        const char* barrier = barrierStrategyNames().name(barriers[si]);
        const LocalPlan b = st[si]->plan(req);
        ASSERT_EQ(b.status, PlanStatus::kSolved) << cs.name << " step " << step << " (" << barrier << "): " << b.message;
        EXPECT_EQ(b.warm_started, step > 0);
        const double rel = std::abs(a.objective - b.objective) / std::max(1.0, std::abs(a.objective));
        const double slack = minClearanceSlack(b, req);
        std::printf("%s, %s: objective Ipopt %.10g (%d it) structured, %s barrier %.10g (%d it), rel diff %.2e, "
                    "violation %.1e, min clearance slack %.2e m\n",
                    cs.name, step == 0 ? "cold" : "warm", a.objective, a.iterations, barrier, b.objective, b.iterations,
                    rel, b.max_constraint_violation, slack);
        EXPECT_LT(rel, 1e-6) << cs.name << " step " << step << " (" << barrier << ")";
        EXPECT_LE(b.max_constraint_violation, settings.constraint_tolerance) << cs.name << " (" << barrier << ")";
        if (cs.obstacle_on_path) {
          // Active: within the support function's smoothing (support_epsilon, conservative) of the bound.
          EXPECT_EQ(b.relaxed_nodes, 0) << cs.name << " step " << step;
          EXPECT_LT(std::abs(slack), 2.0 * settings.support_epsilon_m) << cs.name << " step " << step;
          ++active;
        }
        // Positions and velocities: between the walls the optimum is flat along some directions (measured:
        // 9 mm apart at objectives 4.6e-7 apart, relative).
        double dx = 0.0;
        for (size_t k = 0; k < a.x.size(); ++k) dx = std::max(dx, (a.x[k] - b.x[k]).head<6>().cwiseAbs().maxCoeff());
        std::printf("  largest position / velocity difference %.2e, relaxed nodes %d, required clearance %.3f\n", dx,
                    b.relaxed_nodes, b.required_clearance_m);
        EXPECT_LT(dx, 2e-2) << cs.name << " step " << step << " (" << barrier << "): the plans differ";
      }
      // Next: one step later from the plan's state (warm start from each solver's own solution).
      req.t0_s += settings.dt_s;
      req.x0 = a.x[1];
    }
  }
  EXPECT_GT(active, 0) << "no case had an active obstacle constraint";
}

// Two threads (the Hessian and half of the Fisher border on the helper) give the same plans as one,
// to the last bit, cold and warm.
TEST_F(StructuredTest, TwoThreadsGiveTheSamePlansAsOne) {
  settings.solver = SolverMethod::kStructured;
  LocalPlannerSettings one = settings, two = settings;
  one.solver_threads = 1;
  two.solver_threads = 2;
  LocalPlanner p1(one, iss::issMeasurementModel(scenario)), p2(two, iss::issMeasurementModel(scenario));
  for (const double t0 : {0.0, 30.0}) {
    p1.resetWarmStart();
    p2.resetWarmStart();
    PlanRequest req = iss::issRequest(scenario, reference, t0);
    for (int step = 0; step < 3; ++step) {
      const LocalPlan a = p1.plan(req), b = p2.plan(req);
      ASSERT_EQ(a.status, PlanStatus::kSolved) << "t0 " << t0 << " step " << step << ": " << a.message;
      ASSERT_EQ(b.status, PlanStatus::kSolved) << "t0 " << t0 << " step " << step << ": " << b.message;
      EXPECT_EQ(a.iterations, b.iterations) << "t0 " << t0 << " step " << step;
      EXPECT_EQ(a.objective, b.objective) << "t0 " << t0 << " step " << step;
      double dx = 0.0, du = 0.0;
      for (size_t k = 0; k < a.x.size(); ++k) dx = std::max(dx, (a.x[k] - b.x[k]).cwiseAbs().maxCoeff());
      for (size_t k = 0; k < a.u.size(); ++k) du = std::max(du, (a.u[k] - b.u[k]).cwiseAbs().maxCoeff());
      EXPECT_EQ(dx, 0.0) << "t0 " << t0 << " step " << step;
      EXPECT_EQ(du, 0.0) << "t0 " << t0 << " step " << step;
      std::printf("t0 %.0f step %d: %d iterations, objective %.10g, one thread %.1f ms, two %.1f ms\n", t0, step,
                  a.iterations, a.objective, 1e3 * a.solve_time_s, 1e3 * b.solve_time_s);
      req.t0_s += settings.dt_s;
      req.x0 = a.x[1];
    }
  }
}

// A warm start keeps the previous solution's separating directions where they still separate the
// re-simulated positions (inside the unit ball), and starts no separation row infeasible that the
// cold start's outward normal would start feasible: replans 1 and N / 4 steps later, from the
// planned state plus a velocity offset (the tracked state is never exactly the plan).
TEST_F(StructuredTest, WarmGuessSeparatesWhereverTheOutwardNormalDoes) {
  const model::MeasurementModel mm = iss::issMeasurementModel(scenario);
  PlanRequest req = iss::issRequest(scenario, reference, 30.0);
  LocalPlan out;
  out.gamma = Theta(50, 20, 20, 20);
  const PlanProblem problem = buildProblem(settings, mm, req, &out);
  ASSERT_EQ(problem.nlp.obstacles.size(), 2u);
  StructuredSession session(settings);
  const PlannerNlp& nlp0 = session.prepare(StartKind::kCold, problem.nlp);
  const PrimalDual cold = initialGuess(nlp0, nullptr, -1, problem.force_ball_n, req.world.obstacles);
  const SolveResult res = session.solve(cold, SolveBudget::unlimited(), nullptr);
  ASSERT_EQ(res.status, PlanStatus::kSolved) << res.message;
  ASSERT_TRUE(res.finalized);
  WarmStart warm;
  warm.t0_s = req.t0_s;
  warm.num_obstacles = 2;
  warm.point = res.final_point;
  const int N = settings.horizon_steps;
  // The same solution with every separating direction reversed: none of them separates any more,
  // so each must be replaced by the outward normal.
  WarmStart reversed = warm;
  for (int k = 1; k <= N; ++k) {
    for (int j = 0; j < 2; ++j) reversed.point.w.segment<3>(nlp0.normalIndex(k, j)) *= -1.0;
  }
  int kept = 0, fresh = 0, replaced = 0;
  for (const WarmStart* from : {&warm, &reversed})
  for (int shift : {1, N / 4}) {
    PlanRequest next = req;
    next.t0_s = req.t0_s + shift * settings.dt_s;
    next.x0 = res.plan.segment<model::kNx>(nlp0.blockIndex(shift));
    next.x0.segment<3>(model::kVel) += Vec3(2e-3, -1e-3, 1e-3);
    LocalPlan next_out;
    next_out.gamma = out.gamma;
    const PlanProblem p2 = buildProblem(settings, mm, next, &next_out);
    const PlannerNlp nlp(p2.nlp);
    ASSERT_EQ(warmShift(from, next.t0_s, p2.nlp), shift);
    const PrimalDual g = initialGuess(nlp, from, shift, p2.force_ball_n, next.world.obstacles);
    std::vector<double> c(static_cast<size_t>(nlp.numConstraints())), lo(c.size()), hi(c.size());
    nlp.constraints(g.w.data(), c.data());
    nlp.constraintBounds(lo.data(), hi.data());
    for (int k = 1; k <= N; ++k) {
      const Vec3 pk = g.w.segment<3>(nlp.blockIndex(k) + model::kPos);
      for (int j = 0; j < 2; ++j) {
        const Vec3 n = g.w.segment<3>(nlp.normalIndex(k, j));
        EXPECT_LE(n.squaredNorm(), 1.0 + 1e-12) << "shift " << shift << " node " << k << " obstacle " << j;
        const Vec3 no = outwardNormal(next.world.obstacles[static_cast<size_t>(j)], pk);
        const double sep_outward = nlp.separation(j, no, pk);
        const size_t row = static_cast<size_t>(nlp.obstacleRow(k, j));
        if (sep_outward >= lo[row]) {
          EXPECT_GE(c[row], lo[row] - 1e-12) << "shift " << shift << " node " << k << " obstacle " << j;
        }
        if (from == &reversed) {
          EXPECT_LT((n - no).norm(), 1e-12) << "a reversed direction was kept: shift " << shift << " node " << k;
          ++replaced;
        } else {
          ((n - no).norm() > 1e-12 ? kept : fresh) += 1;
        }
      }
    }
  }
  // The shifted directions are used, not only the outward normals.
  EXPECT_GT(kept, 0);
  std::printf("warm guesses: %d separating directions kept from the previous solution, %d outward normals; "
              "%d reversed ones replaced\n", kept, fresh, replaced);
}
