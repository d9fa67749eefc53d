// The runner's input parsing and output: seed ranges, weighting names, JSON that parses back with
// the field names of the per-run summary, atomic writes.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "rattle/mission/runner.h"

using namespace rattle;

TEST(RunnerIo, SeedRanges) {
  EXPECT_EQ(mission::parseSeeds("3"), (std::vector<unsigned int>{3}));
  EXPECT_EQ(mission::parseSeeds("1-4"), (std::vector<unsigned int>{1, 2, 3, 4}));
  EXPECT_EQ(mission::parseSeeds("1-2,7,9-10"), (std::vector<unsigned int>{1, 2, 7, 9, 10}));
  for (const char* bad : {"", "a", "5-1", "1-", "-3", "1,,2", "1.5", "99999999999"}) {
    EXPECT_THROW(mission::parseSeeds(bad), std::invalid_argument) << bad;
  }
  try {
    mission::parseSeeds("5-1");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("5-1"), std::string::npos) << e.what();
  }
}

TEST(RunnerIo, WeightingNames) {
  EXPECT_EQ(mission::parseWeighting("none"), model::InformationWeighting::Mode::kNone);
  EXPECT_EQ(mission::parseWeighting("covariance"), model::InformationWeighting::Mode::kCovariance);
  EXPECT_EQ(mission::parseWeighting("fixed"), model::InformationWeighting::Mode::kFixed);
  EXPECT_THROW(mission::parseWeighting("maximal"), std::invalid_argument);
}

TEST(RunnerIo, SummaryJsonParsesBackWithTheIssueFieldNames) {
  mission::RunSummary s;
  s.scenario = "iss \"two\" walls";
  s.seed = 7;
  s.weighting = "covariance";
  s.goal_reached = true;
  s.time_to_goal_s = 93.5;
  s.local_plan_status["solved"] = 3;
  s.truth = {9.58, 0.153, 0.143, 0.162};
  s.time_to_precision_s = {30.0, -1.0, 50.0, -1.0};
  mission::PlanRecord p;
  p.t_s = 20.0;
  p.status = "solved";
  p.gamma = {1, 2, 3, 4};
  s.plans.push_back(p);
  s.plans.push_back(p);
  const std::vector<mission::RunSummary> runs{s, s};
  const YAML::Node list = YAML::Load(mission::toJson(runs));
  ASSERT_TRUE(list.IsSequence());
  ASSERT_EQ(list.size(), 2u);
  const YAML::Node n = list[0];
  for (const char* f : {"scenario", "seed", "runner", "weighting", "goal_reached", "time_to_goal_s",
                        "final_position_error_m", "min_clearance_m", "collisions", "left_bounds", "global_plans",
                        "local_plans", "local_plan_status", "fuel_Ns", "torque_impulse_Nms", "truth", "estimate",
                        "sigma", "nees", "time_to_precision_s", "gamma_on_s", "plans"}) {
    EXPECT_TRUE(n[f].IsDefined()) << f;
  }
  EXPECT_EQ(n["scenario"].as<std::string>(), s.scenario);
  EXPECT_EQ(n["runner"].as<std::string>(), "in_process");
  EXPECT_EQ(n["seed"].as<int>(), 7);
  EXPECT_TRUE(n["goal_reached"].as<bool>());
  EXPECT_EQ(n["local_plan_status"]["solved"].as<int>(), 3);
  EXPECT_TRUE(n["time_to_precision_s"][1].IsNull());
  EXPECT_DOUBLE_EQ(n["time_to_precision_s"][2].as<double>(), 50.0);
  ASSERT_EQ(n["plans"].size(), 2u);
  for (const char* f : {"t", "status", "gamma", "predicted_variance", "achieved_variance"}) {
    EXPECT_TRUE(n["plans"][0][f].IsDefined()) << f;
  }
  EXPECT_DOUBLE_EQ(n["plans"][1]["gamma"][3].as<double>(), 4.0);
}

TEST(RunnerIo, AtomicWriteLeavesNoTemporaryAndRefusesAMissingDirectory) {
  const std::string path = ::testing::TempDir() + "/runner_io.json";
  mission::writeFileAtomically(path, "[1]\n");
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_EQ(ss.str(), "[1]\n");
  EXPECT_FALSE(std::ifstream(path + ".tmp").good());
  EXPECT_THROW(mission::writeFileAtomically("/nonexistent-dir/x.json", "x"), std::runtime_error);
}

TEST(RunnerIo, BadScenarioStopsWithItsName) {
  mission::RunnerOptions o;
  o.scenario_file = ::testing::TempDir() + "/no_such_scenario.yaml";
  try {
    mission::runMission(o);
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_scenario.yaml"), std::string::npos) << e.what();
  }
}
