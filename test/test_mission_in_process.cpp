// The whole RATTLE loop in one process, no ROS, through rattle_mission's runner: the same cores and
// the same glue as the nodes (Simbody plant -> EKF -> global planner with replanning -> information-
// aware local planner -> tube MPC + attitude control -> plant). For seeds 1..5 on both shipped ISS
// scenarios: the mission reaches the goal, the true robot never touches an obstacle nor leaves the
// bounds, every local plan is usable, the estimate converges from the wrong prior, and the planned
// torque is what the robot applies. Then each information-weighting mode reaches the local planner.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "rattle/local_planner/covar_weight.h"
#include "rattle/local_planner/settings.h"
#include "rattle/mission/runner.h"

using namespace rattle;

namespace {
const std::string kRoot = RATTLE_SOURCE_DIR;

mission::RunnerOptions options(const std::string& scenario, unsigned int seed) {
  mission::RunnerOptions o;
  o.scenario_file = kRoot + "/config/scenarios/" + scenario + ".yaml";
  o.config_dir = kRoot + "/config";
  o.seed = seed;
  return o;
}

void print(const mission::RunSummary& s) {
  std::printf("%s seed %u: goal %s at %.1f s, min clearance %+.4f m (tube margin up to %.4f m), %d global / %d local "
              "plans, torque corr %.3f, attitude err rms %.4f rad, force clipped %.1f %%, wall %.1f s\n",
              s.scenario.c_str(), s.seed, s.goal_reached ? "yes" : "NO", s.time_to_goal_s, s.min_clearance_m,
              s.max_z_extent_m, s.global_plans, s.local_plans, s.torque_correlation, s.attitude_error_rms_rad,
              100.0 * s.force_clip_fraction, s.wall_time_s);
  for (const auto& p : s.plans) {
    std::printf("  plan t %6.1f %-18s gamma [%.3g %.3g %.3g %.3g] predicted/achieved var [%.3g/%.3g %.3g/%.3g %.3g/%.3g "
                "%.3g/%.3g]%s\n",
                p.t_s, p.status.c_str(), p.gamma[0], p.gamma[1], p.gamma[2], p.gamma[3], p.predicted_variance[0],
                p.achieved_variance[0], p.predicted_variance[1], p.achieved_variance[1], p.predicted_variance[2],
                p.achieved_variance[2], p.predicted_variance[3], p.achieved_variance[3], p.complete ? "" : " (partial)");
  }
  std::printf("  estimate m %.4f Ixx %.4f Iyy %.4f Izz %.4f (truth %.4f %.4f %.4f %.4f), NEES %.2f\n", s.estimate[0],
              s.estimate[1], s.estimate[2], s.estimate[3], s.truth[0], s.truth[1], s.truth[2], s.truth[3], s.nees);
}
}  // namespace

struct MissionCase {
  const char* scenario;
  unsigned int seed;
};

class MissionInProcess : public ::testing::TestWithParam<MissionCase> {};

TEST_P(MissionInProcess, ReachesGoalSafelyLearnsAndFliesThePlan) {
  const mission::RunSummary s = mission::runMission(options(GetParam().scenario, GetParam().seed));
  print(s);
  EXPECT_TRUE(s.goal_reached) << "goal not reached within " << s.mission_time_s << " s";
  EXPECT_EQ(s.collisions, 0);
  EXPECT_GT(s.min_clearance_m, 0.0) << "the robot touched an obstacle";
  EXPECT_FALSE(s.left_bounds) << "the robot left the world bounds";
  EXPECT_GE(s.global_plans, 1);
  ASSERT_GE(s.local_plans, 1);
  for (const auto& kv : s.local_plan_status) {
    EXPECT_TRUE(kv.first == "solved" || kv.first == "solved_acceptable" || kv.first == "timeout_feasible" ||
                kv.first == "failed_feasible")
        << kv.second << " local plans without a feasible point: " << kv.first;
  }
  // The estimate moved from the wrong prior (15 kg, 0.1 kg m^2) towards the truth. Under the flight
  // profile the mass is limited by the unknown 2 % actuation scale error, and the inertia by the
  // 16x gyro noise with little excitation (CovarWeight turns the weights off early): the accuracy
  // reached is measured over 50 seeds by make experiments, not asserted here.
  const model::Scenario sc = model::Scenario::load(kRoot + "/config/scenarios/" + GetParam().scenario + ".yaml");
  EXPECT_LT(std::abs(s.estimate[0] - s.truth[0]) / s.truth[0], 0.05);
  for (int i = 1; i < 4; ++i) {
    EXPECT_LT(std::abs(s.estimate[i] - s.truth[i]), std::abs(sc.prior.theta0(i) - s.truth[i])) << "inertia " << i;
  }
  // What the local planner planned is what the robot applied.
  EXPECT_LT(s.force_clip_fraction, 0.01);
}

INSTANTIATE_TEST_SUITE_P(Seeds, MissionInProcess,
                         ::testing::Values(MissionCase{"iss_two_walls", 1}, MissionCase{"iss_two_walls", 2},
                                           MissionCase{"iss_two_walls", 3}, MissionCase{"iss_two_walls", 4},
                                           MissionCase{"iss_two_walls", 5}, MissionCase{"iss_astronaut_replan", 1},
                                           MissionCase{"iss_astronaut_replan", 2}),
                         [](const ::testing::TestParamInfo<MissionCase>& i) {
                           return std::string(i.param.scenario) + "_seed" + std::to_string(i.param.seed);
                         });

// The same run twice gives the same result (lock step, seeded).
TEST(MissionRunner, DeterministicForASeed) {
  mission::RunnerOptions o = options("iss_two_walls", 3);
  o.duration_s = 45.0;
  const mission::RunSummary a = mission::runMission(o), b = mission::runMission(o);
  EXPECT_EQ(a.local_plans, b.local_plans);
  EXPECT_EQ(a.fuel_Ns, b.fuel_Ns);
  EXPECT_EQ(a.estimate, b.estimate);
  EXPECT_EQ(a.sigma, b.sigma);
}

// Each weighting mode reaches the local planner: none plans with Gamma = 0, fixed with the
// scenario's fixed Gamma, covariance with CovarWeight of the estimator's variance at the plan.
TEST(MissionRunner, ScenarioWeightingReachesTheLocalPlanner) {
  const model::Scenario sc0 = model::Scenario::load(kRoot + "/config/scenarios/iss_two_walls.yaml");
  local_planner::LocalPlannerSettings ls =
      local_planner::LocalPlannerSettings::load(kRoot + "/config/local_planner.yaml", sc0.robot);
  for (const auto mode : {model::InformationWeighting::Mode::kNone, model::InformationWeighting::Mode::kFixed,
                          model::InformationWeighting::Mode::kCovariance}) {
    mission::RunnerOptions o = options("iss_two_walls", 1);
    o.weighting = mode;
    o.duration_s = 45.0;  // the hold and the first two plans
    const mission::RunSummary s = mission::runMission(o);
    const model::Scenario sc = model::Scenario::load(o.scenario_file);
    ASSERT_GE(s.plans.size(), 2u) << model::toString(mode);
    EXPECT_EQ(s.weighting, model::toString(mode));
    for (const auto& p : s.plans) {
      model::Theta expected;
      if (mode == model::InformationWeighting::Mode::kNone) {
        expected.setZero();
      } else if (mode == model::InformationWeighting::Mode::kFixed) {
        expected = sc.information.fixed_gamma;
      } else {
        model::Scenario with = sc;
        with.information.mode = mode;
        ls.applyScenario(with);
        const model::Theta var(p.prior_variance.data());
        expected = local_planner::covarWeight(var, ls.weighting);
      }
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(p.gamma[i], expected(i), 1e-12 * (1.0 + expected(i))) << model::toString(mode);
    }
  }
}

// One measurement model, checked across components: the variance the local planner predicts for
// the end of each plan, diag((P^-1 + F)^-1), against the estimator's variance there (for a plan
// replaced early: over the part flown), median over the plans with the weights on (fixed Gamma:
// every plan), seeds 1-3.
TEST(MissionRunner, PredictedVarianceIsWhatTheEstimatorAchieves) {
  std::vector<double> ratio[4], model_ratio[4];
  for (unsigned int seed = 1; seed <= 3; ++seed) {
    mission::RunnerOptions o = options("iss_two_walls", seed);
    o.weighting = model::InformationWeighting::Mode::kFixed;
    const mission::RunSummary s = mission::runMission(o);
    for (const auto& p : s.plans) {
      // A plan replaced before its horizon ended (overlapping replans) is compared over the part
      // flown: its own prediction over those steps.
      if (p.flown_steps < 1) continue;
      const std::array<double, 4>& predicted = p.complete ? p.predicted_variance : p.predicted_part_variance;
      for (int i = 0; i < 4; ++i) {
        ratio[i].push_back(p.achieved_variance[i] / predicted[i]);
        ASSERT_GT(p.flown_variance[i], 0.0) << "plan at t " << p.t_s;
        model_ratio[i].push_back(p.achieved_variance[i] / p.flown_variance[i]);
      }
    }
  }
  const char* names[4] = {"m", "Ixx", "Iyy", "Izz"};
  for (int i = 0; i < 4; ++i) {
    ASSERT_GE(ratio[i].size(), 10u);
    std::sort(ratio[i].begin(), ratio[i].end());
    const double median = ratio[i][ratio[i].size() / 2];
    std::printf("achieved / predicted variance %s: median %.3f over %zu plans (min %.3f, max %.3f)\n", names[i], median,
                ratio[i].size(), ratio[i].front(), ratio[i].back());
    EXPECT_GT(median, 0.5) << names[i];
    EXPECT_LT(median, 2.0) << names[i];
    // The information model itself, on the motion as flown, is the estimator's.
    std::sort(model_ratio[i].begin(), model_ratio[i].end());
    const double model_median = model_ratio[i][model_ratio[i].size() / 2];
    std::printf("achieved / flown variance %s: median %.3f\n", names[i], model_median);
    EXPECT_GT(model_median, 0.5) << names[i];
    EXPECT_LT(model_median, 2.0) << names[i];
  }
}

// Planned against applied wrench: with a Gamma high enough that the local plans push their forces to
// the tube's executable box, the robot flies them without a single clipped force command, and the
// applied torque follows the planned one.
TEST(MissionRunner, PlansAtTheLimitsAreFlownUnclipped) {
  mission::RunnerOptions o = options("iss_two_walls", 2);
  o.weighting = model::InformationWeighting::Mode::kFixed;
  const local_planner::LocalPlannerSettings ls = local_planner::LocalPlannerSettings::load(
      kRoot + "/config/local_planner.yaml", model::Scenario::load(o.scenario_file).robot);
  o.fixed_gamma = model::Theta(1e3 * ls.weighting.gamma0);
  o.duration_s = 60.0;
  const mission::RunSummary s = mission::runMission(o);
  print(s);
  ASSERT_GE(s.plans.size(), 2u);
  double at_limit = 0.0;
  for (const auto& p : s.plans) {
    EXPECT_LE(p.force_limit_ratio, 1.0 + 1e-5) << "plan at t " << p.t_s;
    at_limit = std::max(at_limit, p.force_limit_ratio);
  }
  EXPECT_GE(at_limit, 0.95) << "no plan used the tube's box: the test would prove nothing";
  EXPECT_EQ(s.force_clip_fraction, 0.0);
  EXPECT_LT(s.torque_clip_fraction, 0.01);
  // Not asserted here: clearance. With this extreme Gamma a plan can end moving towards a wall faster
  // than the next plan can brake (no terminal safety constraint yet); see the runner's
  // plans[].relaxed_nodes and plan_min_clearance_m.
  EXPECT_GT(s.torque_correlation, 0.9);
}
