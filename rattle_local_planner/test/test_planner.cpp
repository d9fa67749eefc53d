// Closed problems on the ISS two-walls scenario: information gain, switching off, clearance,
// goal, warm start, budget and input validation.
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "iss_segment.h"
#include "rattle/local_planner/covar_weight.h"
#include "rattle/model/rigid_body.h"

using namespace rattle;
using namespace rattle::local_planner;

namespace {

class IssPlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    settings = LocalPlannerSettings::load(iss::sourcePath("config/local_planner.yaml"));
    // Results must not depend on this machine's speed: the budget here is iterations, not time.
    settings.wall_time_budget_s = 120.0;
    scenario = model::Scenario::load(iss::sourcePath("config/scenarios/iss_two_walls.yaml"));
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
  LocalPlanner planner(settings);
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
  // Mass information at least doubles; inertia information grows by orders of magnitude.
  EXPECT_GT(informed.fisher_diag(0), 2.0 * plain.fisher_diag(0));
  for (int i = 1; i < 4; ++i) EXPECT_GT(informed.fisher_diag(i), 100.0 * plain.fisher_diag(i));
  expectWithinInputBounds(plain);
  expectWithinInputBounds(informed);
  ::testing::Test::RecordProperty("fisher_gain_mass", informed.fisher_diag(0) / plain.fisher_diag(0));
}

TEST_F(IssPlannerTest, WeightingSwitchesOffWhenEveryVarianceIsAtItsFloor) {
  LocalPlanner planner(settings);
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
  LocalPlanner planner(settings);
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
  LocalPlanner planner(settings);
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
  LocalPlanner planner(settings);
  const LocalPlan p = planner.plan(iss::issRequest(scenario, reference, 0.0));
  EXPECT_TRUE(p.status == PlanStatus::kTimeoutFeasible || p.status == PlanStatus::kTimeoutNoFeasible)
      << toString(p.status);
  if (hasPlan(p.status)) {
    EXPECT_LT(p.max_constraint_violation, 1e-5);
  } else {
    EXPECT_TRUE(p.x.empty());
  }
}

TEST_F(IssPlannerTest, CancelFromAnotherThreadStopsTheSolve) {
  // An unreachable tolerance: without the cancel this solve runs to its 120 s budget or to
  // max_iterations.
  settings.tolerance = 1e-30;
  settings.constraint_tolerance = 1e-30;
  settings.max_iterations = 100000;
  LocalPlanner planner(settings);
  LocalPlan p;
  std::atomic<bool> started{false};
  std::thread solver([&] {
    started = true;
    p = planner.plan(iss::issRequest(scenario, reference, 0.0));
  });
  while (!started) std::this_thread::yield();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  planner.cancel();
  solver.join();
  EXPECT_TRUE(p.status == PlanStatus::kTimeoutFeasible || p.status == PlanStatus::kTimeoutNoFeasible)
      << toString(p.status);
  EXPECT_LT(p.solve_time_s, settings.wall_time_budget_s);
  EXPECT_LT(p.iterations, settings.max_iterations);
  // A cancel request made before a plan starts does not stop it: plan() clears it on entry.
  settings.tolerance = 1e-6;
  settings.constraint_tolerance = 1e-6;
  settings.max_iterations = 400;
  LocalPlanner fresh(settings);
  fresh.cancel();
  const LocalPlan q = fresh.plan(iss::issRequest(scenario, reference, 0.0));
  EXPECT_EQ(q.status, PlanStatus::kSolved) << toString(q.status);
}

TEST_F(IssPlannerTest, RejectsInvalidRequests) {
  LocalPlanner planner(settings);
  PlanRequest req = iss::issRequest(scenario, reference, 0.0);
  EXPECT_EQ(planner.validate(req), "");

  PlanRequest bad = req;
  bad.x0(3) = std::nan("");
  EXPECT_EQ(planner.plan(bad).status, PlanStatus::kInvalidInput);
  bad = req;
  bad.covariance(1, 1) = -1e-3;
  const LocalPlan p = planner.plan(bad);
  EXPECT_EQ(p.status, PlanStatus::kInvalidInput);
  EXPECT_NE(p.message.find("positive definite"), std::string::npos) << p.message;
  bad = req;
  bad.covariance(0, 1) = 1.0;  // not symmetric
  EXPECT_EQ(planner.plan(bad).status, PlanStatus::kInvalidInput);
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
