#include <fstream>

#include <gtest/gtest.h>

#include "rattle/local_planner/covar_weight.h"
#include "rattle/local_planner/settings.h"
#include "rattle/model/config.h"

using namespace rattle::local_planner;

// Hand-computed with the flight values alpha = 2.2, beta = 5, floors [0.03, 1e-4, 1e-4, 1e-4],
// gamma_0 = [50, 20, 20, 20]:
//   m:   1.0  > 0.066   -> 50 exp(-5 * 0.03 / 1.0)   = 50 exp(-0.15) = 43.035398821...
//   Ixx: 0.01 > 2.2e-4  -> 20 exp(-5 * 1e-4 / 0.01)  = 20 exp(-0.05) = 19.024588490...
//   Iyy: 2e-4 <= 2.2e-4 -> 0
//   Izz: 1e-3 > 2.2e-4  -> 20 exp(-5 * 1e-4 / 1e-3)  = 20 exp(-0.5)  = 12.130613194...
TEST(CovarWeight, MatchesHandComputedValues) {
  CovarWeightSettings s;
  const Theta g = covarWeight((Theta() << 1.0, 0.01, 2e-4, 1e-3).finished(), s);
  EXPECT_NEAR(g(0), 43.035398821, 1e-8);
  EXPECT_NEAR(g(1), 19.024588490, 1e-8);
  EXPECT_EQ(g(2), 0.0);
  EXPECT_NEAR(g(3), 12.130613194, 1e-8);
}

TEST(CovarWeight, ThresholdIsInclusiveAndWeightJumpsAbove) {
  CovarWeightSettings s;
  const Theta at_threshold = s.alpha * s.variance_floor;
  EXPECT_TRUE(covarWeight(at_threshold, s).isZero(0.0));
  // Just above: gamma_0 exp(-beta / alpha) = 50 exp(-2.272727...) = 5.1515... for m.
  const Theta above = at_threshold * (1.0 + 1e-12);
  const Theta g = covarWeight(above, s);
  EXPECT_NEAR(g(0), 50.0 * 0.10303080346176416, 1e-8);
  EXPECT_NEAR(g(1), 20.0 * 0.10303080346176416, 1e-8);
}

TEST(CovarWeight, AllAtFloorSwitchesOff) {
  CovarWeightSettings s;
  EXPECT_TRUE(covarWeight(s.variance_floor, s).isZero(0.0));
  EXPECT_TRUE(covarWeight(0.5 * s.variance_floor, s).isZero(0.0));
}

TEST(CovarWeight, IncreasesWithVarianceTowardsGamma0) {
  CovarWeightSettings s;
  const Theta g1 = covarWeight(Theta::Constant(0.1), s);
  const Theta g2 = covarWeight(Theta::Constant(10.0), s);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(g1(i), g2(i));
    EXPECT_LT(g2(i), s.gamma0(i));
  }
}

TEST(CovarWeight, NoneAndFixedModes) {
  CovarWeightSettings s;
  s.mode = CovarWeightSettings::Mode::kNone;
  EXPECT_TRUE(covarWeight(Theta::Constant(10.0), s).isZero(0.0));
  s.mode = CovarWeightSettings::Mode::kFixed;
  s.fixed_gamma << 1.0, 2.0, 3.0, 4.0;
  EXPECT_EQ(covarWeight(Theta::Constant(1e-9), s), s.fixed_gamma);
}

TEST(Settings, LoadsTheShippedFileWithFlightDefaults) {
  const auto s = LocalPlannerSettings::load(std::string(RATTLE_SOURCE_DIR) + "/config/local_planner.yaml",
                                            rattle::model::RobotDescription::load(std::string(RATTLE_SOURCE_DIR) + "/config/astrobee.yaml"));
  EXPECT_EQ(s.horizon_steps, 40);
  EXPECT_DOUBLE_EQ(s.dt_s, 0.3);
  EXPECT_DOUBLE_EQ(s.weighting.alpha, 2.2);
  EXPECT_DOUBLE_EQ(s.weighting.beta, 5.0);
  EXPECT_EQ(s.weighting.gamma0, (Theta() << 50, 20, 20, 20).finished());
  EXPECT_EQ(s.fisher_variant, FisherVariant::kPriorAware);
  EXPECT_TRUE(s.exact_hessian);
  EXPECT_EQ(s.solver, SolverMethod::kStructured);  // Ipopt (the reference) is selectable
  EXPECT_EQ(s.barrier, BarrierStrategy::kMonotone);
}

TEST(Settings, UnknownSolverMethodNamesFileAndField) {
  const std::string file = ::testing::TempDir() + "/local_planner_bad_method.yaml";
  {
    YAML::Node root = YAML::LoadFile(std::string(RATTLE_SOURCE_DIR) + "/config/local_planner.yaml");
    root["solver"]["method"] = "riccati";
    std::ofstream(file) << root;
  }
  try {
    LocalPlannerSettings::load(file, rattle::model::RobotDescription());
    FAIL() << "expected ConfigError";
  } catch (const rattle::model::ConfigError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(std::string(e.what()).find("solver.method"), std::string::npos) << e.what();
  }
}

TEST(Settings, BadValueNamesFileAndField) {
  const std::string file = ::testing::TempDir() + "/local_planner_bad.yaml";
  {
    YAML::Node root = YAML::LoadFile(std::string(RATTLE_SOURCE_DIR) + "/config/local_planner.yaml");
    root["horizon"]["dt"] = -0.3;
    std::ofstream(file) << root;
  }
  try {
    LocalPlannerSettings::load(file, rattle::model::RobotDescription());
    FAIL() << "expected ConfigError";
  } catch (const rattle::model::ConfigError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(std::string(e.what()).find("horizon.dt"), std::string::npos) << e.what();
  }
}

TEST(Settings, SolverThreadsOutOfRangeNamesFileAndField) {
  for (const int threads : {0, 3}) {
    const std::string file = ::testing::TempDir() + "/local_planner_bad_threads.yaml";
    {
      YAML::Node root = YAML::LoadFile(std::string(RATTLE_SOURCE_DIR) + "/config/local_planner.yaml");
      root["solver"]["threads"] = threads;
      std::ofstream(file) << root;
    }
    try {
      LocalPlannerSettings::load(file, rattle::model::RobotDescription());
      FAIL() << "expected ConfigError for threads " << threads;
    } catch (const rattle::model::ConfigError& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_NE(std::string(e.what()).find("solver.threads"), std::string::npos) << e.what();
    }
  }
}

// The scenario's information_weighting reaches the planner: each mode gives the Gamma it names.
TEST(Settings, ScenarioWeightingReachesThePlanner) {
  rattle::model::Scenario sc =
      rattle::model::Scenario::load(std::string(RATTLE_SOURCE_DIR) + "/config/scenarios/iss_two_walls.yaml");
  auto s = LocalPlannerSettings::load(std::string(RATTLE_SOURCE_DIR) + "/config/local_planner.yaml", sc.robot);
  const Theta wide_variance = (Theta() << 15.0, 5e-3, 5e-3, 5e-3).finished();  // well above the floors
  sc.information.mode = rattle::model::InformationWeighting::Mode::kNone;
  s.applyScenario(sc);
  EXPECT_EQ(covarWeight(wide_variance, s.weighting), Theta::Zero());
  sc.information.mode = rattle::model::InformationWeighting::Mode::kFixed;
  sc.information.fixed_gamma << 1.0, 2.0, 3.0, 4.0;
  s.applyScenario(sc);
  EXPECT_EQ(covarWeight(wide_variance, s.weighting), sc.information.fixed_gamma);
  EXPECT_EQ(covarWeight(Theta::Constant(1e-9), s.weighting), sc.information.fixed_gamma);  // not switched off
  sc.information.mode = rattle::model::InformationWeighting::Mode::kCovariance;
  s.applyScenario(sc);
  const Theta g = covarWeight(wide_variance, s.weighting);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(g(i), 0.0) << i;
    EXPECT_LT(g(i), s.weighting.gamma0(i)) << i;
  }
  EXPECT_EQ(covarWeight(Theta::Constant(1e-9), s.weighting), Theta::Zero());  // below alpha x floor: off
}

TEST(Settings, WeightingModeInThePlannerFileIsRejected) {
  const std::string file = ::testing::TempDir() + "/local_planner_mode.yaml";
  {
    YAML::Node root = YAML::LoadFile(std::string(RATTLE_SOURCE_DIR) + "/config/local_planner.yaml");
    root["information"]["weighting"]["mode"] = "none";
    std::ofstream(file) << root;
  }
  try {
    LocalPlannerSettings::load(file, rattle::model::RobotDescription::load(std::string(RATTLE_SOURCE_DIR) +
                                                                         "/config/astrobee.yaml"));
    FAIL() << "expected ConfigError";
  } catch (const rattle::model::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("information.weighting.mode"), std::string::npos) << e.what();
  }
}
