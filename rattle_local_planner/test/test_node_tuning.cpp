// The local planner node's settings (`node` block) and live tuning: the reconfigure values start
// from the file and the scenario, a bad value is refused naming the field and the old settings stay,
// a valid change reaches the settings; a file without the node block stops start-up naming it.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "../node/local_planner_tuning.h"

using rattle::local_planner::CovarWeightSettings;
using rattle::local_planner_node::TunedSettings;
using rattle::local_planner_node::Tuning;

namespace {
const std::string kRoot = RATTLE_SOURCE_DIR;
rattle::model::Scenario scenario() { return rattle::model::Scenario::load(kRoot + "/config/scenarios/iss_two_walls.yaml"); }
}  // namespace

TEST(LocalPlannerTuning, StartsFromTheFileAndTheScenario) {
  const Tuning t(kRoot + "/config/local_planner.yaml", scenario());
  const rattle::LocalPlannerConfig c = t.toConfig();
  EXPECT_DOUBLE_EQ(c.alpha, 2.2);
  EXPECT_DOUBLE_EQ(c.beta, 5.0);
  EXPECT_DOUBLE_EQ(c.gamma0_m, 50.0);
  EXPECT_DOUBLE_EQ(c.variance_floor_m, 0.03);
  EXPECT_DOUBLE_EQ(c.weight_position_x, 10.0);
  EXPECT_DOUBLE_EQ(c.weight_torque_z, 1.0);
  EXPECT_DOUBLE_EQ(c.replan_period, 12.0);  // the file's value
  EXPECT_EQ(c.weighting_mode, rattle::LocalPlanner_covariance);  // iss_two_walls: covariance
  EXPECT_DOUBLE_EQ(t.current().node.max_state_age_s, 1.0);
  EXPECT_DOUBLE_EQ(t.current().node.tube_status_timeout_s, 1.0);
}

TEST(LocalPlannerTuning, BadValueIsRefusedNamingTheFieldAndTheOldSettingsStay) {
  Tuning t(kRoot + "/config/local_planner.yaml", scenario());
  for (auto bad : {+[](rattle::LocalPlannerConfig& c) { c.alpha = 0.0; },
                   +[](rattle::LocalPlannerConfig& c) { c.weight_force_y = 0.0; },
                   +[](rattle::LocalPlannerConfig& c) { c.replan_period = 0.0; },
                   +[](rattle::LocalPlannerConfig& c) { c.weighting_mode = 7; }}) {
    rattle::LocalPlannerConfig c = t.toConfig();
    bad(c);
    TunedSettings out;
    std::string why;
    EXPECT_FALSE(t.apply(c, &out, &why));
    EXPECT_FALSE(why.empty());
  }
  rattle::LocalPlannerConfig c = t.toConfig();
  c.alpha = 0.0;
  TunedSettings out;
  std::string why;
  ASSERT_FALSE(t.apply(c, &out, &why));
  EXPECT_NE(why.find("information.weighting.alpha"), std::string::npos) << why;
  EXPECT_NE(why.find("local_planner.yaml"), std::string::npos) << why;
  EXPECT_DOUBLE_EQ(t.current().planner.weighting.alpha, 2.2);
  EXPECT_DOUBLE_EQ(t.toConfig().alpha, 2.2);
}

TEST(LocalPlannerTuning, ValidChangeReachesTheSettings) {
  Tuning t(kRoot + "/config/local_planner.yaml", scenario());
  rattle::LocalPlannerConfig c = t.toConfig();
  c.weighting_mode = rattle::LocalPlanner_none;
  c.gamma0_izz = 3.0;
  c.variance_floor_ixx = 2e-4;
  c.weight_position_y = 4.0;
  c.weight_attitude_w = 0.5;
  c.terminal_scale = 2.0;
  c.replan_period = 6.0;
  TunedSettings out;
  std::string why;
  ASSERT_TRUE(t.apply(c, &out, &why)) << why;
  EXPECT_EQ(out.planner.weighting.mode, CovarWeightSettings::Mode::kNone);
  EXPECT_DOUBLE_EQ(out.planner.weighting.gamma0(3), 3.0);
  EXPECT_DOUBLE_EQ(out.planner.weighting.variance_floor(1), 2e-4);
  EXPECT_DOUBLE_EQ(out.planner.weight_position(1), 4.0);
  EXPECT_DOUBLE_EQ(out.planner.weight_attitude(0), 0.5);
  EXPECT_DOUBLE_EQ(out.planner.terminal_scale, 2.0);
  EXPECT_DOUBLE_EQ(out.node.replan_period_s, 6.0);
  // What is not tunable stays the file's (and the robot's limits stay applied).
  EXPECT_EQ(out.planner.horizon_steps, 40);
  EXPECT_DOUBLE_EQ(out.planner.torque_max_body(0), t.current().planner.torque_max_body(0));
  EXPECT_DOUBLE_EQ(t.toConfig().replan_period, 6.0);
}

TEST(LocalPlannerTuning, FileWithoutTheNodeBlockStopsStartUpNamingIt) {
  YAML::Node y = YAML::LoadFile(kRoot + "/config/local_planner.yaml");
  y.remove("node");
  const std::string file = ::testing::TempDir() + "local_planner_without_node.yaml";
  {
    std::ofstream f(file);
    f << y;
  }
  try {
    Tuning t(file, scenario());
    FAIL() << "loaded a file without the node block";
  } catch (const rattle::model::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("node"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), file);
  }
  std::remove(file.c_str());
}
