// Closed problems on the ISS two-walls scenario: information gain, switching off, clearance,
// goal, warm start, budget and input validation.
#include <cstdlib>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <thread>

#include <gtest/gtest.h>

#include "iss_segment.h"
#include "rattle/local_planner/covar_weight.h"
#include "rattle/model/config.h"
#include "rattle/model/rigid_body.h"

using namespace rattle;
using namespace rattle::local_planner;

namespace {

class IssPlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    settings = LocalPlannerSettings::load(iss::sourcePath("config/local_planner.yaml"),
                                         model::RobotDescription::load(iss::sourcePath("config/astrobee.yaml")));
    // Results must not depend on this machine's speed: the budget here is iterations, not time.
    // (120 s was not enough: under qemu-aarch64 a cold solve takes 80-120 s of wall clock.)
    settings.wall_time_budget_s = 1e6;
    // RATTLE_TEST_SOLVER=ipopt|structured and RATTLE_TEST_BARRIER=monotone|adaptive run the suite
    // with another solver than config/local_planner.yaml's; RATTLE_TEST_PRINT=<level> prints its
    // iterations.
    if (const char* v = std::getenv("RATTLE_TEST_SOLVER")) {
      const SolverMethod* m = solverMethodNames().find(v);
      ASSERT_NE(m, nullptr) << "RATTLE_TEST_SOLVER=" << v << ": expected one of " << solverMethodNames().list();
      settings.solver = *m;
    }
    if (const char* v = std::getenv("RATTLE_TEST_BARRIER")) {
      const BarrierStrategy* b = barrierStrategyNames().find(v);
      ASSERT_NE(b, nullptr) << "RATTLE_TEST_BARRIER=" << v << ": expected one of " << barrierStrategyNames().list();
      settings.barrier = *b;
    }
    if (const char* v = std::getenv("RATTLE_TEST_PRINT")) settings.print_level = std::atoi(v);
    scenario = model::Scenario::load(iss::sourcePath("config/scenarios/iss_two_walls.yaml"));
    // The benign profile's measurement model: under the flight profile's 16x gyro noise the
    // information term is far weaker and, from the scenario prior, the warm start from the shifted
    // solution took more iterations than the cold start (181 against 141), see the README.
    scenario.applyProfile(iss::sourcePath("config/profiles/benign.yaml"));
    reference = iss::issReference(scenario);
  }
  void expectWithinInputBounds(const LocalPlan& p) const {
    for (const auto& u : p.u) {
      EXPECT_TRUE((u.head<3>().cwiseAbs().array() <= settings.force_max_body.array() + 1e-9).all()) << u.transpose();
      EXPECT_TRUE((u.tail<3>().cwiseAbs().array() <= settings.torque_max_body.array() + 1e-9).all()) << u.transpose();
    }
  }
  LocalPlannerSettings settings;
  model::Scenario scenario;
  ReferenceTrajectory reference;
};

}  // namespace

TEST_F(IssPlannerTest, InformationWeightingRaisesEveryParameterWithinInputBounds) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  PlanRequest req = iss::issRequest(scenario, reference, 0.0);
  req.override_gamma = true;
  req.gamma.setZero();
  const LocalPlan plain = planner.plan(req);
  planner.resetWarmStart();
  req.gamma = settings.weighting.gamma0;
  const LocalPlan informed = planner.plan(req);
  ASSERT_TRUE(hasPlan(plain.status)) << toString(plain.status);
  ASSERT_TRUE(hasPlan(informed.status)) << toString(informed.status);
  EXPECT_EQ(plain.gamma, Theta::Zero());
  EXPECT_EQ(informed.gamma, settings.weighting.gamma0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(informed.fisher_diag(i), plain.fisher_diag(i)) << "parameter " << i;
    EXPECT_LT(informed.predicted_variance(i), plain.predicted_variance(i)) << "parameter " << i;
  }
  // Mass information grows by a good part: the tracking plan itself already carries most of it
  // (its velocity change along the reference, seen by the odometry velocity; about 1.5x here);
  // inertia information grows by orders of magnitude.
  EXPECT_GT(informed.fisher_diag(0), 1.3 * plain.fisher_diag(0));
  for (int i = 1; i < 4; ++i) EXPECT_GT(informed.fisher_diag(i), 100.0 * plain.fisher_diag(i));
  expectWithinInputBounds(plain);
  expectWithinInputBounds(informed);
  ::testing::Test::RecordProperty("fisher_gain_mass", informed.fisher_diag(0) / plain.fisher_diag(0));
}

TEST_F(IssPlannerTest, WeightingSwitchesOffWhenEveryVarianceIsAtItsFloor) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  PlanRequest req = iss::issRequest(scenario, reference, 0.0);
  req.covariance = settings.weighting.variance_floor.asDiagonal();
  EXPECT_EQ(planner.gammaFor(req), Theta::Zero());
  const LocalPlan at_floor = planner.plan(req);
  ASSERT_TRUE(hasPlan(at_floor.status));
  EXPECT_EQ(at_floor.gamma, Theta::Zero());
  planner.resetWarmStart();
  req.covariance = scenario.prior.variance0.asDiagonal();
  req.override_gamma = true;
  req.gamma.setZero();
  const LocalPlan unweighted = planner.plan(req);
  ASSERT_TRUE(hasPlan(unweighted.status));
  // Gamma = 0 removes the information term, so the two problems and their solutions coincide.
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(at_floor.fisher_diag(i), unweighted.fisher_diag(i), 1e-6 * unweighted.fisher_diag(i));
  // Above the floor the weighting is on again.
  req.override_gamma = false;
  EXPECT_TRUE((planner.gammaFor(req).array() > 0.0).all());
}

TEST_F(IssPlannerTest, PlansKeepClearanceBetweenNodesAndEndNearTheSegmentGoal) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  for (double t0 : {12.0, 24.0, 33.0}) {
    planner.resetWarmStart();
    const PlanRequest req = iss::issRequest(scenario, reference, t0);
    const LocalPlan p = planner.plan(req);
    ASSERT_TRUE(hasPlan(p.status)) << "t0 " << t0 << ": " << toString(p.status);
    EXPECT_GT(p.gamma.minCoeff(), 0.0);
    ASSERT_EQ(p.x.size(), static_cast<size_t>(settings.horizon_steps + 1));
    EXPECT_LT((p.x[0] - req.x0).norm(), 1e-9);
    // Dense re-check: integrate every step in 30 sub-steps from the planned node with its input.
    double min_clearance = 1e9;
    for (size_t k = 0; k < p.u.size(); ++k) {
      model::State x = p.x[k];
      for (int s = 0; s <= 30; ++s) {
        min_clearance = std::min(min_clearance, scenario.world.clearance(x.segment<3>(model::kPos)));
        EXPECT_GE(scenario.world.clearance(x.segment<3>(model::kPos)), -1e-6) << "t0 " << t0 << " step " << k;
        x = model::rk4Integrate(x, p.u[k], req.theta_hat, p.dt_s / 30.0, 1);
      }
      // The plan itself is dynamically consistent with rk4Step.
      EXPECT_LT((model::rk4Step(p.x[k], p.u[k], req.theta_hat, p.dt_s) - p.x[k + 1]).cwiseAbs().maxCoeff(), 1e-5);
    }
    const Vec3 goal = reference.sample(t0 + settings.horizon_steps * settings.dt_s).segment<3>(model::kPos);
    EXPECT_LT((p.x.back().segment<3>(model::kPos) - goal).norm(), scenario.goal.position_tolerance) << "t0 " << t0;
    expectWithinInputBounds(p);
    std::printf("t0 %.0f: min clearance beyond the robot radius %.3f m, end error %.3f m, %d iterations\n", t0,
                min_clearance, (p.x.back().segment<3>(model::kPos) - goal).norm(), p.iterations);
  }
}

TEST_F(IssPlannerTest, WarmStartFromTheShiftedSolutionConvergesInFewerIterations) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  PlanRequest req = iss::issRequest(scenario, reference, 30.0);
  const LocalPlan cold = planner.plan(req);
  ASSERT_TRUE(hasPlan(cold.status));
  EXPECT_FALSE(cold.warm_started);
  req.t0_s += settings.dt_s;
  req.x0 = cold.x[1];
  const LocalPlan warm = planner.plan(req);
  EXPECT_TRUE(warm.warm_started);
  EXPECT_EQ(warm.status, PlanStatus::kSolved);
  EXPECT_LT(warm.iterations, cold.iterations);
  EXPECT_LT(warm.kkt_error, 1e-5);
}

TEST_F(IssPlannerTest, ExhaustedBudgetIsAStatusNotAnException) {
  settings.wall_time_budget_s = 1e-6;
  for (const BudgetClock clock : {BudgetClock::kWall, BudgetClock::kThreadCpu}) {
    settings.budget_clock = clock;
    LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
    const LocalPlan p = planner.plan(iss::issRequest(scenario, reference, 0.0));
    EXPECT_TRUE(p.status == PlanStatus::kTimeoutFeasible || p.status == PlanStatus::kTimeoutNoFeasible)
        << toString(p.status);
    if (hasPlan(p.status)) {
      EXPECT_LT(p.max_constraint_violation, 1e-5);
    } else {
      EXPECT_TRUE(p.x.empty());
    }
  }
}

TEST(SolveBudget, ThreadCpuBudgetCountsOnlyTheThreadsOwnWork) {
  // Time the thread spends not running (asleep here; waiting for a core on a busy host) uses up a
  // wall budget but not a CPU-time one.
  const SolveBudget cpu(0.05, BudgetClock::kThreadCpu);
  const SolveBudget wall(0.05, BudgetClock::kWall);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  EXPECT_TRUE(wall.expired());
  EXPECT_FALSE(cpu.expired()) << cpu.elapsed() << " s of CPU time while asleep";
  EXPECT_LT(cpu.elapsed(), 0.01);
  // Work of the thread does use it up (bounded wait, so a lost clock fails instead of hanging).
  const auto t0 = std::chrono::steady_clock::now();
  volatile double sink = 0.0;
  while (!cpu.expired() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) sink = sink + 1.0;
  EXPECT_TRUE(cpu.expired());
  EXPECT_GE(cpu.elapsed(), 0.05);
  EXPECT_FALSE(SolveBudget::unlimited().expired());
  EXPECT_TRUE(SolveBudget(0.0, BudgetClock::kThreadCpu).expired());
}

TEST_F(IssPlannerTest, CancelFromAnotherThreadStopsTheSolve) {
  // An unreachable tolerance: without the cancel this solve runs to its 600 s budget or to
  // max_iterations (a lost cancel fails the test below instead of hanging it). The cancelled solve
  // stops within 0.5 s natively and within 30-70 s under qemu-aarch64, far below the budget.
  settings.wall_time_budget_s = 600.0;
  settings.tolerance = 1e-30;
  settings.constraint_tolerance = 1e-30;
  settings.max_iterations = 100000;
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  LocalPlan p;
  std::thread solver([&] { p = planner.plan(iss::issRequest(scenario, reference, 0.0)); });
  // Whether the cancel arrives before or during the solve, the solve stops (the request persists).
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  planner.cancel();
  solver.join();
  EXPECT_EQ(p.status, PlanStatus::kCancelled) << toString(p.status) << ": " << p.message;
  EXPECT_TRUE(p.x.empty());
  EXPECT_LT(p.solve_time_s, 0.5 * settings.wall_time_budget_s);
  EXPECT_LT(p.iterations, settings.max_iterations);
  // A cancel made before a plan starts is not lost: that plan stops at once; after
  // resetCancel() plans run normally.
  settings.tolerance = 1e-6;
  settings.constraint_tolerance = 1e-6;
  settings.max_iterations = 400;
  LocalPlanner fresh(settings, iss::issMeasurementModel(scenario));
  fresh.cancel();
  const LocalPlan stopped = fresh.plan(iss::issRequest(scenario, reference, 0.0));
  EXPECT_EQ(stopped.status, PlanStatus::kCancelled) << toString(stopped.status);
  EXPECT_LE(stopped.iterations, 1);
  fresh.resetCancel();
  const LocalPlan q = fresh.plan(iss::issRequest(scenario, reference, 0.0));
  EXPECT_EQ(q.status, PlanStatus::kSolved) << toString(q.status);
}

namespace {
/// The point between r_from and r_to (where the clearance beyond the robot radius passes
/// `clearance`) at that clearance.
Vec3 placeAtClearance(const model::World& w, const Vec3& r_from, const Vec3& r_to, double clearance) {
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (w.clearance(r_from + mid * (r_to - r_from)) > clearance ? lo : hi) = mid;
  }
  return r_from + lo * (r_to - r_from);
}
}  // namespace

TEST(StartAwareClearance, FullClearanceWhenClearRisingFromTheStartWhenInsideOrApproaching) {
  model::World w;
  model::Ellipsoid e;
  e.center_world = Vec3::Zero();
  e.semi_axes = Vec3(0.5, 0.5, 0.5);
  w.obstacles.push_back(e);
  const double rho = 0.18, dt = 0.3, a = 0.005, v = 0.05, slack = 1e-3;
  const int N = 40;
  EscapeModel m;
  m.brake_accel_mps2 = 2.0 * a;
  m.escape_accel_mps2 = a;
  m.escape_speed_mps = v;
  const auto q = Eigen::Quaterniond::Identity();
  // Clear and at rest: rho at every node.
  auto c = startAwareClearance(model::makeState(Vec3(0.8, 0, 0), Vec3::Zero(), q, Vec3::Zero()), w, rho, N, dt, m, slack);
  ASSERT_EQ(c.size(), static_cast<size_t>(N + 1));
  for (double ck : c) EXPECT_EQ(ck, rho);
  // Inside the margin (distance 0.6 - 0.5 = 0.1 < rho), at rest: from the start's own distance up
  // to rho, following 0.1 + a t^2 / 2 until the escape speed.
  c = startAwareClearance(model::makeState(Vec3(0.6, 0, 0), Vec3::Zero(), q, Vec3::Zero()), w, rho, N, dt, m, slack);
  EXPECT_NEAR(c[0], 0.1 - slack, 1e-9);
  EXPECT_NEAR(c[2], 0.1 + 0.5 * a * 0.36 - slack, 1e-9);
  for (int k = 1; k <= N; ++k) EXPECT_GE(c[k], c[k - 1]);
  EXPECT_EQ(c[N], rho);
  // Clear (0.25 m) but approaching at 0.04 m/s: braking at 2a takes 0.04^2 / (4 a) = 0.08 m, so
  // the required clearance dips below rho to 0.17 m after 4 s, then recovers to rho.
  c = startAwareClearance(model::makeState(Vec3(0.75, 0, 0), Vec3(-0.04, 0, 0), q, Vec3::Zero()), w, rho, N, dt, m,
                          slack);
  EXPECT_EQ(c[1], rho);
  const double c_min = *std::min_element(c.begin(), c.end());  // at the nodes next to t = 4 s
  EXPECT_GE(c_min, 0.25 - 0.08 - slack - 1e-12);
  EXPECT_NEAR(c_min, 0.25 - 0.08 - slack, 1e-4);
  EXPECT_EQ(c[N], rho);
  // Bounds: inside and at rest, unchanged; outside and moving out, widened, then back to the bounds.
  model::Bounds b;
  b.min = Vec3::Zero();
  b.max = Vec3::Ones();
  std::vector<Vec3> lo, hi;
  startAwareBounds(model::makeState(Vec3::Constant(0.5), Vec3::Zero(), q, Vec3::Zero()), b, N, dt, m, &lo, &hi);
  for (int k = 0; k <= N; ++k) EXPECT_TRUE(lo[k] == b.min && hi[k] == b.max) << k;
  startAwareBounds(model::makeState(Vec3(1.01, 0.5, 0.5), Vec3(0.02, 0, 0), q, Vec3::Zero()), b, N, dt, m, &lo, &hi);
  EXPECT_NEAR(hi[0](0), 1.01, 1e-12);
  EXPECT_NEAR(hi[6](0), 1.01 + 0.02 * 1.8 - 0.5 * 2.0 * a * 1.8 * 1.8, 1e-12);  // braking takes 0.02 / 2a = 2 s
  EXPECT_GT(hi[6](0), 1.01);
  EXPECT_EQ(hi[N](0), 1.0);
  EXPECT_TRUE(lo[6] == b.min);
  EXPECT_EQ(hi[6](1), 1.0);
}

// Tracking error and noise put the start state of a closed-loop plan inside the inflated obstacle
// margin, or close to it with a velocity towards the wall. The robot cannot leave the margin within
// one step (0.5 a dt^2 < 1 mm), so with the full clearance required from node 1 on the
// problem is infeasible; the start-state-aware clearance must give a feasible plan that keeps
// clear of the wall and returns to the full margin.
TEST_F(IssPlannerTest, PlansFromAStartInsideTheObstacleMarginOrHeadingIntoIt) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  const PlanRequest base = iss::issRequest(scenario, reference, 19.0);
  const Vec3 r_ref = base.x0.segment<3>(model::kPos);
  const Vec3 towards_wall(0.0, 0.3, 0.0);  // +y: wall_1's near face is at y = -8.55
  struct Case {
    double clearance_m, speed_to_wall_mps;
  };
  // Inside the margin at rest; outside it (the margin is 0.026 m) heading in at the speed that takes
  // 0.045 m to stop with the force available in every direction (the tube's untightened world box,
  // 0.0866 N, at the prior's 15 kg: 0.023 m/s).
  const double a = std::min(settings.force_max_body.minCoeff(), settings.defaultForceMaxWorld().minCoeff()) /
                   scenario.prior.theta0(0);
  for (const Case c : {Case{0.010, 0.0}, Case{0.060, std::sqrt(2.0 * 0.045 * a)}}) {
    planner.resetWarmStart();
    PlanRequest req = base;
    const Vec3 r0 = placeAtClearance(scenario.world, r_ref, r_ref + towards_wall, c.clearance_m);
    req.x0.segment<3>(model::kPos) = r0;
    req.x0.segment<3>(model::kVel) = Vec3(0.0, c.speed_to_wall_mps, 0.0);
    const LocalPlan p = planner.plan(req);
    ASSERT_TRUE(hasPlan(p.status)) << "x0 clearance " << c.clearance_m << ": " << toString(p.status) << " " << p.message;
    EXPECT_GT(p.relaxed_nodes, 0);
    EXPECT_LT(p.relaxed_nodes, settings.horizon_steps);
    EXPECT_LT(p.max_constraint_violation, 1e-5);
    double min_clearance = 1e9;
    for (size_t k = 1; k < p.x.size(); ++k) {
      const double ck = scenario.world.clearance(p.x[k].segment<3>(model::kPos));
      min_clearance = std::min(min_clearance, ck);
      EXPECT_GT(ck, 0.0) << "node " << k;
    }
    // By the end of the horizon the full margin holds again.
    EXPECT_GE(scenario.world.clearance(p.x.back().segment<3>(model::kPos)), p.required_clearance_m - 1e-5);
    expectWithinInputBounds(p);
    std::printf("x0 clearance %.3f m, %.2f m/s to the wall: %s, %d relaxed nodes, min node clearance %.4f m, "
                "margin %.4f m\n",
                c.clearance_m, c.speed_to_wall_mps, toString(p.status), p.relaxed_nodes, min_clearance,
                p.required_clearance_m);
  }
}

namespace {
/// Over the obstacles of `world`: the least of (distance beyond radius + margin) minus the depth that
/// braking at a needs to stop the approach of state x (outward normal . velocity < 0). Negative:
/// a plan starting at x cannot keep the margin.
double brakingReserve(const model::World& world, double margin, const State& x, double a) {
  const Vec3 r = x.segment<3>(model::kPos), v = x.segment<3>(model::kVel);
  double worst = 1e9;
  for (const auto& e : world.obstacles) {
    const double rate = outwardNormal(e, r).dot(v);
    const double depth = rate < 0.0 ? rate * rate / (2.0 * a) : 0.0;
    worst = std::min(worst, model::signedDistance(e, r) - world.robot_radius - margin - depth);
  }
  return worst;
}
}  // namespace

namespace {
/// A straight reference from r0 at constant velocity v over the 15 s after base.t0_s (attitude
/// and rates of base.x0), and the request of base started on it at rest in rotation, Gamma = 0
/// (no information term: the plan follows the reference).
ReferenceTrajectory straightReference(const PlanRequest& base, const Vec3& r0, const Vec3& v) {
  ReferenceTrajectory ref;
  for (int i = 0; i <= 60; ++i) {
    const double t = base.t0_s + 0.25 * i;
    State x = base.x0;
    x.segment<3>(model::kPos) = r0 + (t - base.t0_s) * v;
    x.segment<3>(model::kVel) = v;
    x.segment<3>(model::kOmega).setZero();
    EXPECT_TRUE(ref.add(t, x));
  }
  return ref;
}
PlanRequest onStraightReference(const PlanRequest& base, const ReferenceTrajectory& ref, const Vec3& r0,
                                const Vec3& v) {
  PlanRequest req = base;
  req.x0.segment<3>(model::kPos) = r0;
  req.x0.segment<3>(model::kVel) = v;
  req.x0.segment<3>(model::kOmega).setZero();
  req.reference = &ref;
  req.override_gamma = true;
  req.gamma.setZero();
  return req;
}
/// The plan of `req` with terminal braking on and off (settings otherwise `s`).
LocalPlan planBraking(LocalPlannerSettings s, const model::MeasurementModel& mm, const PlanRequest& req,
                      bool braking) {
  s.terminal_braking = braking;
  LocalPlanner planner(s, mm);
  return planner.plan(req);
}
}  // namespace

// Terminal braking: the robot and the reference move towards wall_1 from 0.11 m of clearance, the
// reference reaching the margin (0.026 m) at the end of the 12 s horizon. With terminal braking the
// plan's last node can still stop
// its approach outside the margin at the deceleration the start-aware margins assume (the next plan
// starts there); without it the same plan ends approaching faster than that (so the case needs it).
TEST_F(IssPlannerTest, PlansEndWhereTheyCanStillBrakeOutsideTheClearance) {
  const PlanRequest base = iss::issRequest(scenario, reference, 19.0);
  const Vec3 r_ref = base.x0.segment<3>(model::kPos);
  const Vec3 r0 = placeAtClearance(scenario.world, r_ref, r_ref + Vec3(0.0, 0.3, 0.0), 0.11);
  ASSERT_NEAR(scenario.world.clearance(r0), 0.11, 1e-6);
  const Vec3 v_ref(0.0, (0.11 - 0.026) / (settings.horizon_steps * settings.dt_s), 0.0);
  const ReferenceTrajectory into_wall = straightReference(base, r0, v_ref);
  double a_brake = 0.0, reserve[2] = {0.0, 0.0};
  const PlanRequest req = onStraightReference(base, into_wall, r0, v_ref);
  for (bool braking : {true, false}) {
    const LocalPlan p = planBraking(settings, iss::issMeasurementModel(scenario), req, braking);
    ASSERT_TRUE(hasPlan(p.status)) << "braking " << braking << ": " << toString(p.status) << " " << p.message;
    EXPECT_LT(p.max_constraint_violation, 1e-5);
    EXPECT_EQ(p.relaxed_nodes, 0);
    if (braking) {
      a_brake = p.terminal_brake_accel_mps2;
      ASSERT_GT(a_brake, 0.0);
    } else {
      EXPECT_EQ(p.terminal_brake_accel_mps2, 0.0);
    }
    reserve[braking ? 0 : 1] = brakingReserve(req.world, p.required_clearance_m, p.x.back(), a_brake);
    const Vec3 v_end = p.x.back().segment<3>(model::kVel);
    if (braking) {
      // The plan's own account of that reserve, and the stop it hands on past its end: straight
      // from the last velocity at the braking deceleration, under the prior mass's force.
      EXPECT_LE(p.terminal_brake_reserve_m, reserve[0] + 1e-9);  // also over the world bounds
      EXPECT_GE(p.terminal_brake_reserve_m, -1e-4);
      ASSERT_GT(v_end.norm(), 1e-3);
      EXPECT_NEAR(p.stop_duration_s, v_end.norm() / a_brake, 1e-12);
      EXPECT_LT((p.stop_force_world + req.theta_hat(0) * a_brake * v_end.normalized()).norm(), 1e-12);
    } else {
      EXPECT_EQ(p.terminal_brake_reserve_m, std::numeric_limits<double>::infinity());
      EXPECT_EQ(p.stop_duration_s, 0.0);
      EXPECT_TRUE(p.stop_force_world.isZero(0.0));
    }
    std::printf("terminal braking %s: end clearance %.4f m (margin %.4f m), speed towards the wall %.4f m/s, braking "
                "reserve %+.4f m (a %.4f m/s^2)\n",
                braking ? "on " : "off", scenario.world.clearance(p.x.back().segment<3>(model::kPos)),
                p.required_clearance_m, p.x.back()(model::kVel + 1), reserve[braking ? 0 : 1], a_brake);
  }
  EXPECT_GE(reserve[0], -1e-4);
  EXPECT_LT(reserve[1], -1e-3);
}

// Terminal braking for the world bounds: the robot and the reference rise towards the top of the
// box from 0.25 m below it, the reference reaching 5 mm below it at the end of the horizon. With
// braking the last node can stop its rise inside the box at the braking deceleration; without it
// the plan ends rising faster than that.
TEST_F(IssPlannerTest, PlansEndWhereTheyCanStillBrakeInsideTheBounds) {
  const PlanRequest base = iss::issRequest(scenario, reference, 19.0);
  Vec3 r0 = base.x0.segment<3>(model::kPos);
  r0.z() = scenario.world.bounds.max.z() - 0.25;
  ASSERT_GT(scenario.world.clearance(r0), 0.1);
  const Vec3 v_ref(0.0, 0.0, (0.25 - 0.005) / (settings.horizon_steps * settings.dt_s));
  const ReferenceTrajectory up = straightReference(base, r0, v_ref);
  double a_brake = 0.0, reserve[2] = {0.0, 0.0};
  const PlanRequest req = onStraightReference(base, up, r0, v_ref);
  for (bool braking : {true, false}) {
    const LocalPlan p = planBraking(settings, iss::issMeasurementModel(scenario), req, braking);
    ASSERT_TRUE(hasPlan(p.status)) << "braking " << braking << ": " << toString(p.status) << " " << p.message;
    EXPECT_LT(p.max_constraint_violation, 1e-5);
    EXPECT_EQ(p.relaxed_bound_nodes, 0);
    if (braking) a_brake = p.terminal_brake_accel_mps2;
    ASSERT_GT(a_brake, 0.0);
    const State& xN = p.x.back();
    const double rise = std::max(0.0, xN(model::kVel + 2));
    reserve[braking ? 0 : 1] = scenario.world.bounds.max.z() - xN(model::kPos + 2) - rise * rise / (2.0 * a_brake);
    if (braking) EXPECT_NEAR(p.terminal_brake_reserve_m, std::min(reserve[0], p.terminal_brake_reserve_m), 1e-12);
    std::printf("terminal braking %s: end %.4f m below the top, rising at %.4f m/s, braking reserve %+.4f m "
                "(a %.4f m/s^2)\n",
                braking ? "on " : "off", scenario.world.bounds.max.z() - xN(model::kPos + 2), xN(model::kVel + 2),
                reserve[braking ? 0 : 1], a_brake);
  }
  EXPECT_GE(reserve[0], -1e-4);
  EXPECT_LT(reserve[1], -1e-3);
}

// The same for the world bounds: x0 just inside the bounds and leaving faster than it can brake
// must still give a plan that comes back inside by the end of the horizon. The speed is 0.04 m/s
// scaled by the authority a (force available in every direction / prior mass) against 0.01 m/s^2
// (0.15 N / 15 kg), so that braking takes 4 s whatever the limit: with the tube's untightened box
// (a = 0.0058 m/s^2) 0.023 m/s, which takes 4.6 cm > 2 cm to stop.
TEST_F(IssPlannerTest, PlansFromAStartLeavingTheBoundsFasterThanItCanBrake) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  PlanRequest req = iss::issRequest(scenario, reference, 0.0);
  req.x0(model::kPos + 1) = scenario.world.bounds.min(1) + 0.02;
  const double a = std::min(settings.force_max_body.minCoeff(), settings.defaultForceMaxWorld().minCoeff()) /
                   scenario.prior.theta0(0);
  const double v0 = 0.04 * a / 0.01;
  ASSERT_GT(v0 * v0 / (2.0 * a), 0.02);  // cannot brake inside the bounds
  req.x0(model::kVel + 1) = -v0;
  const LocalPlan p = planner.plan(req);
  ASSERT_TRUE(hasPlan(p.status)) << toString(p.status) << " " << p.message;
  EXPECT_GT(p.relaxed_bound_nodes, 0);
  EXPECT_LT(p.max_constraint_violation, 1e-5);
  // No deeper outside than braking at 0.9 of that authority takes.
  double y_min = 1e9;
  for (const auto& x : p.x) y_min = std::min(y_min, x(model::kPos + 1));
  EXPECT_GT(y_min, scenario.world.bounds.min(1) + 0.02 - v0 * v0 / (2.0 * 0.9 * a) - 1e-3);
  std::printf("leaving the bounds at %.4f m/s from 0.02 m inside: %s, %d relaxed nodes, deepest %.4f m outside\n",
              v0, toString(p.status), p.relaxed_bound_nodes, scenario.world.bounds.min(1) - y_min);
  EXPECT_TRUE(scenario.world.bounds.contains(p.x.back().segment<3>(model::kPos)));
  expectWithinInputBounds(p);
}

TEST_F(IssPlannerTest, WarmSolveStoppedAtTheFirstIterationDoesNotBreakLaterWarmPlans) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  PlanRequest req = iss::issRequest(scenario, reference, 0.0);
  req.force_max_world = Vec3::Constant(0.07);  // a tube's executable limit, as the node passes it
  const LocalPlan cold = planner.plan(req);
  ASSERT_EQ(cold.status, PlanStatus::kSolved) << toString(cold.status);
  // The first warm solve is cancelled before Ipopt has factorised anything.
  planner.cancel();
  req.t0_s = settings.dt_s;
  req.x0 = cold.x[1];
  const LocalPlan stopped = planner.plan(req);
  EXPECT_FALSE(stopped.status == PlanStatus::kSolved) << toString(stopped.status);
  planner.resetCancel();
  // Later plans still solve: step 2 starts cold (the stopped plan left no usable warm start),
  // steps 3 and 4 are the warm application's first re-solves after its stopped first solve.
  for (int step = 2; step <= 4; ++step) {
    req.t0_s = step * settings.dt_s;
    req.x0 = cold.x[static_cast<size_t>(step)];
    const LocalPlan p = planner.plan(req);
    EXPECT_EQ(p.status, PlanStatus::kSolved) << "step " << step << ": " << toString(p.status) << " " << p.message;
    if (step >= 3) {
      EXPECT_TRUE(p.warm_started) << "step " << step;
    }
  }
}

TEST_F(IssPlannerTest, APlannerWithoutAMeasurementModelIsRejected) {
  try {
    LocalPlanner planner(settings, model::MeasurementModel());
    FAIL() << "constructed without a measurement model";
  } catch (const model::ConfigError& e) {
    EXPECT_EQ(e.field(), "measurement_noise.rate_hz");
  }
}

TEST_F(IssPlannerTest, RejectsInvalidRequests) {
  LocalPlanner planner(settings, iss::issMeasurementModel(scenario));
  PlanRequest req = iss::issRequest(scenario, reference, 0.0);
  EXPECT_TRUE(planner.validate(req).valid()) << planner.validate(req).message;

  PlanRequest bad = req;
  bad.x0(3) = std::nan("");
  EXPECT_EQ(planner.plan(bad).status, PlanStatus::kInvalidInput);
  EXPECT_EQ(planner.plan(bad).invalid_reason, InvalidReason::kStateNotFinite);
  bad = req;
  bad.covariance(1, 1) = -1e-3;
  const LocalPlan p = planner.plan(bad);
  EXPECT_EQ(p.status, PlanStatus::kInvalidInput);
  EXPECT_EQ(p.invalid_reason, InvalidReason::kCovarianceNotPositiveDefinite) << toString(p.invalid_reason);
  EXPECT_NE(p.message.find("positive definite"), std::string::npos) << p.message;
  bad = req;
  bad.covariance(0, 1) = 1.0;  // not symmetric
  EXPECT_EQ(planner.plan(bad).invalid_reason, InvalidReason::kCovarianceNotSymmetric);
  bad = req;
  bad.x0.segment<4>(model::kQuat) *= 1.0 + 2.0 * model::kUnitQuaternionTolerance;
  EXPECT_EQ(planner.validate(bad).reason, InvalidReason::kQuaternionNotUnit);
  bad = req;
  bad.x0.segment<4>(model::kQuat) *= 1.0 + 0.5 * model::kUnitQuaternionTolerance;
  EXPECT_TRUE(planner.validate(bad).valid());
  ReferenceTrajectory empty;
  bad = req;
  bad.reference = &empty;
  EXPECT_EQ(planner.plan(bad).status, PlanStatus::kInvalidInput);
  bad = req;
  bad.theta_hat(0) = 0.0;
  EXPECT_EQ(planner.plan(bad).status, PlanStatus::kInvalidInput);
}

TEST(ReferenceTrajectory, InterpolatesAndHoldsTheEnd) {
  ReferenceTrajectory ref;
  const auto q = Eigen::Quaterniond::Identity();
  EXPECT_TRUE(ref.add(0.0, model::makeState(Vec3::Zero(), Vec3(0.1, 0, 0), q, Vec3::Zero())));
  EXPECT_TRUE(ref.add(10.0, model::makeState(Vec3(1, 0, 0), Vec3(0.1, 0, 0), q, Vec3::Zero())));
  EXPECT_FALSE(ref.add(10.0, model::makeState(Vec3(2, 0, 0), Vec3::Zero(), q, Vec3::Zero())));
  EXPECT_NEAR(ref.sample(2.5)(0), 0.25, 1e-12);
  EXPECT_NEAR(ref.sample(20.0)(0), 1.0, 1e-12);
  EXPECT_EQ(ref.sample(20.0)(3), 0.0);
  EXPECT_NEAR(ref.sample(-5.0)(0), 0.0, 1e-12);
}


// The structured method fails without a feasible iterate on cold starts at rest near wall_1 with
// the reference running into it at 0.03-0.04 m/s (the information term on); with the Ipopt
// fallback (the default) the same request gets a plan, flagged as the fallback's.
TEST_F(IssPlannerTest, FallsBackToIpoptWhereTheStructuredMethodFails) {
  if (settings.solver != SolverMethod::kStructured) GTEST_SKIP() << "the fallback is the structured solver's";
  const PlanRequest base = iss::issRequest(scenario, reference, 19.0);
  const Vec3 r_ref = base.x0.segment<3>(model::kPos);
  int structured_failed = 0;
  for (double speed : {0.02, 0.03, 0.04}) {
    const Vec3 r0 = placeAtClearance(scenario.world, r_ref, r_ref + Vec3(0.0, 0.3, 0.0), 0.08);
    const ReferenceTrajectory ref = straightReference(base, r0, Vec3(0.0, speed, 0.0));
    PlanRequest req = onStraightReference(base, ref, r0, Vec3::Zero());
    req.override_gamma = false;  // the covariance weighting: the information term on
    LocalPlannerSettings s = settings;
    ASSERT_TRUE(s.ipopt_fallback);
    s.ipopt_fallback = false;
    const LocalPlan alone = LocalPlanner(s, iss::issMeasurementModel(scenario)).plan(req);
    const LocalPlan with = LocalPlanner(settings, iss::issMeasurementModel(scenario)).plan(req);
    ASSERT_TRUE(hasPlan(with.status)) << speed << ": " << toString(with.status) << " " << with.message;
    EXPECT_LT(with.max_constraint_violation, 1e-5);
    EXPECT_FALSE(alone.fallback_solver);
    EXPECT_EQ(with.fallback_solver, alone.status == PlanStatus::kFailedNoFeasible) << speed;
    if (with.fallback_solver) {
      ++structured_failed;
      EXPECT_GT(with.iterations, alone.iterations);  // both solves counted
    }
    std::printf("reference %.2f m/s into the wall: structured %s (%d iterations), with the fallback %s (%d)\n", speed,
                toString(alone.status), alone.iterations, toString(with.status), with.iterations);
  }
  EXPECT_GT(structured_failed, 0) << "no case needs the fallback any more: pick a harder one";
}
