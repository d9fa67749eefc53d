// The global planner on the shipped ISS scenarios (statistical, seeded) and its status values.
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "rattle/model/config.h"
#include "test_support.h"

#if defined(__SANITIZE_ADDRESS__)
// make sanitize: OMPL 1.5.2's SST leaks its witnesses (scripts/sanitize/lsan.supp). libompl is built
// without frame pointers, so with ASan's fast unwinder the allocation stacks of those leaks end
// inside libompl, short of the SST frame the suppression names; the slow unwinder finds it. Only
// this test runs SST; ASAN_OPTIONS still overrides this default.
extern "C" const char* __asan_default_options() { return "fast_unwind_on_malloc=0"; }
#endif

using namespace rattle;
using namespace rattle::global_planner;
using namespace rattle::global_planner::testing;

namespace {

struct Stats {
  int exact{0};
  int checked{0};
};

// 100 seeds, 1 s budget each: at least 99 exact plans; every plan re-checked at 1 mm with the exact
// clearance is clear by the margin, inside the bounds and the velocity box, reproduced by propagating
// its inputs, and ends inside the goal region.
void runStatistical(const std::string& scenario, bool with_insertions) {
  const GlobalPlannerSettings s = defaultSettings();
  Problem prob = scenarioProblem(scenario, with_insertions);
  GlobalPlanner planner(s);
  planner.setWorld(prob.world);
  Stats st;
  for (unsigned seed = 1; seed <= 100; ++seed) {
    PlanRequest req = prob.request;
    req.seed = seed;
    req.time_budget_s = 1.0;
    const PlanResult r = planner.plan(req);
    if (!r.exact()) {
      ADD_FAILURE() << scenario << " seed " << seed << ": " << toString(r.status) << " " << r.reason;
      continue;
    }
    ++st.exact;
    ASSERT_GE(r.plan.rows.size(), 2u);
    EXPECT_NEAR(r.plan.mass_kg, req.mass_kg, 0.0);
    const DenseCheck dc = denseCheck(r.plan, prob.world, s.velocity_max_world, 1e-3);
    EXPECT_GE(dc.min_clearance_m, s.clearance_margin_m) << "seed " << seed;
    EXPECT_TRUE(dc.in_bounds) << "seed " << seed;
    EXPECT_TRUE(dc.velocity_ok) << "seed " << seed;
    EXPECT_LT(dc.max_reproduction_error, 1e-9) << "seed " << seed;
    const PlanRow& end = r.plan.rows.back();
    EXPECT_LE((end.r_world - req.goal_position_world).norm(), s.goal_position_tolerance_m);
    EXPECT_LE(end.v_world.norm(), s.goal_velocity_tolerance_mps);
    EXPECT_TRUE(end.F_world.isZero());
    EXPECT_NEAR(r.plan.rows.front().r_world.x(), req.start_world(0), 1e-12);
    // one row per primitive
    for (size_t i = 0; i + 1 < r.plan.rows.size(); ++i) {
      EXPECT_NEAR(r.plan.rows[i + 1].t_s - r.plan.rows[i].t_s, s.primitive_duration_s, 1e-9);
    }
    ++st.checked;
  }
  EXPECT_GE(st.exact, 99) << scenario;
  ::testing::Test::RecordProperty("exact_of_100", st.exact);
}

}  // namespace

TEST(GlobalPlanner, TwoWallsStatistical) { runStatistical("config/scenarios/iss_two_walls.yaml", false); }

TEST(GlobalPlanner, AstronautPresentStatistical) {
  runStatistical("config/scenarios/iss_astronaut_replan.yaml", true);
}

TEST(GlobalPlanner, SameSeedSamePlan) {
  Problem prob = scenarioProblem("config/scenarios/iss_two_walls.yaml", false);
  GlobalPlanner planner(defaultSettings());
  planner.setWorld(prob.world);
  prob.request.seed = 42;
  const PlanResult a = planner.plan(prob.request);
  const PlanResult b = planner.plan(prob.request);
  ASSERT_TRUE(a.exact());
  ASSERT_EQ(a.plan.rows.size(), b.plan.rows.size());
  for (size_t i = 0; i < a.plan.rows.size(); ++i) {
    EXPECT_EQ(a.plan.rows[i].r_world, b.plan.rows[i].r_world);
    EXPECT_EQ(a.plan.rows[i].F_world, b.plan.rows[i].F_world);
  }
}

TEST(GlobalPlanner, MassEstimateShapesThePlan) {
  Problem prob = scenarioProblem("config/scenarios/iss_two_walls.yaml", false);
  GlobalPlanner planner(defaultSettings());
  planner.setWorld(prob.world);
  prob.request.mass_kg = 15.0;  // the estimator's prior
  const PlanResult r = planner.plan(prob.request);
  ASSERT_TRUE(r.exact());
  EXPECT_EQ(r.plan.mass_kg, 15.0);
  // 0.1 N for 2 s on 15 kg changes the speed by 0.01333 m/s.
  for (size_t i = 0; i + 1 < r.plan.rows.size(); ++i) {
    const Vec3 dv = r.plan.rows[i + 1].v_world - r.plan.rows[i].v_world;
    EXPECT_NEAR(dv.norm(), r.plan.rows[i].F_world.norm() * 2.0 / 15.0, 1e-12);
  }
}

TEST(GlobalPlanner, StatusValues) {
  const GlobalPlannerSettings s = defaultSettings();
  Problem prob = scenarioProblem("config/scenarios/iss_two_walls.yaml", false);
  GlobalPlanner planner(s);
  planner.setWorld(prob.world);

  PlanRequest r = prob.request;
  r.start_world.head<3>() = Vec3(10.3, -8.5, 4.9);  // inside wall_1
  EXPECT_EQ(planner.plan(r).status, PlanStatus::kInvalidStart);
  r = prob.request;
  r.start_world(4) = 0.2;  // beyond the velocity box
  EXPECT_EQ(planner.plan(r).status, PlanStatus::kInvalidStart);
  r = prob.request;
  r.start_world(0) = std::nan("");
  EXPECT_EQ(planner.plan(r).status, PlanStatus::kInvalidStart);
  r = prob.request;
  r.goal_position_world = Vec3(12.0, -8.0, 5.0);  // outside the bounds
  const PlanResult g = planner.plan(r);
  EXPECT_EQ(g.status, PlanStatus::kInvalidGoal);
  EXPECT_NE(g.reason.find("bounds"), std::string::npos);
  r.goal_position_world = Vec3(11.2, -9.0, 4.9);  // inside wall_2
  EXPECT_EQ(planner.plan(r).status, PlanStatus::kInvalidGoal);
  r = prob.request;
  r.mass_kg = std::nan("");
  EXPECT_EQ(planner.plan(r).status, PlanStatus::kInvalidRequest);
  r = prob.request;
  r.start_world.head<3>() = r.goal_position_world + Vec3(0.05, 0.0, 0.0);
  const PlanResult here = planner.plan(r);
  EXPECT_EQ(here.status, PlanStatus::kExactSolution);
  EXPECT_EQ(here.plan.rows.size(), 1u);
}

// A goal sealed off by a slab across the whole volume: approximate (best effort) or timeout.
TEST(GlobalPlanner, UnreachableGoalGivesApproximateOrTimeout) {
  GlobalPlannerSettings s = defaultSettings();
  Problem prob = scenarioProblem("config/scenarios/iss_two_walls.yaml", false);
  model::Ellipsoid slab;
  slab.id = "slab";
  slab.center_world = Vec3(10.75, -8.2, 4.75);
  slab.semi_axes = Vec3(3.0, 0.02, 3.0);
  prob.world.obstacles.push_back(slab);
  {
    GlobalPlanner planner(s);
    planner.setWorld(prob.world);
    PlanRequest r = prob.request;
    r.time_budget_s = 0.1;
    const PlanResult res = planner.plan(r);
    EXPECT_EQ(res.status, PlanStatus::kApproximateSolution) << res.reason;
    EXPECT_GT(res.position_error_m, 0.2);
    EXPECT_FALSE(res.plan.empty());
    EXPECT_LT(res.solve_time_s, 5.0);
  }
  s.return_approximate = false;
  GlobalPlanner planner(s);
  planner.setWorld(prob.world);
  PlanRequest r = prob.request;
  r.time_budget_s = 0.1;
  const PlanResult res = planner.plan(r);
  EXPECT_EQ(res.status, PlanStatus::kTimeout);
  EXPECT_TRUE(res.plan.empty());
}

// OMPL's control planners run on the same problem; whatever they return is checked the same way.
TEST(GlobalPlanner, OmplPlannersOnSameProblemAreSound) {
  const GlobalPlannerSettings s = defaultSettings();
  Problem prob = scenarioProblem("config/scenarios/iss_two_walls.yaml", false);
  GlobalPlanner planner(s);
  planner.setWorld(prob.world);
  int exact = 0;
  for (Algorithm a : allAlgorithms()) {
    PlanRequest r = prob.request;
    r.algorithm = a;
    r.goal_position_world = r.start_world.head<3>() + Vec3(0.0, 0.4, 0.0);  // short hop, same side
    r.time_budget_s = 1.0;
    const PlanResult res = planner.plan(r);
    EXPECT_TRUE(res.status == PlanStatus::kExactSolution || res.status == PlanStatus::kApproximateSolution ||
                res.status == PlanStatus::kTimeout)
        << toString(a) << ": " << toString(res.status);
    if (res.plan.empty()) continue;
    exact += res.exact();
    const DenseCheck dc = denseCheck(res.plan, prob.world, s.velocity_max_world, 1e-3);
    EXPECT_GE(dc.min_clearance_m, s.clearance_margin_m) << toString(a);
    EXPECT_TRUE(dc.in_bounds) << toString(a);
    EXPECT_LT(dc.max_reproduction_error, 1e-9) << toString(a);
  }
  EXPECT_GE(exact, 3);  // rattle and most OMPL planners solve this hop well within 1 s
}

TEST(Plan, ResampleAndStateAt) {
  Problem prob = scenarioProblem("config/scenarios/iss_two_walls.yaml", false);
  GlobalPlanner planner(defaultSettings());
  planner.setWorld(prob.world);
  const PlanResult r = planner.plan(prob.request);
  ASSERT_TRUE(r.exact());
  const Plan fine = r.plan.resampled(0.5);
  EXPECT_EQ(fine.rows.size(), 4 * (r.plan.rows.size() - 1) + 1);
  EXPECT_NEAR(fine.duration(), r.plan.duration(), 1e-12);
  EXPECT_NEAR(fine.fuel(), r.plan.fuel(), 1e-12);
  for (double t = 0.0; t <= r.plan.duration(); t += 0.37) {
    EXPECT_LT((fine.stateAt(t) - r.plan.stateAt(t)).cwiseAbs().maxCoeff(), 1e-12) << t;
  }
  const DenseCheck dc = denseCheck(fine, prob.world, Vec3::Constant(0.05));
  EXPECT_LT(dc.max_reproduction_error, 1e-9);
  EXPECT_EQ(planner.checkPlan(fine), MotionCheck::kValid);
}

TEST(GlobalPlanner, CheckPlanSeesNewObstacle) {
  Problem prob = scenarioProblem("config/scenarios/iss_two_walls.yaml", false);
  GlobalPlanner planner(defaultSettings());
  planner.setWorld(prob.world);
  const PlanResult r = planner.plan(prob.request);
  ASSERT_TRUE(r.exact());
  const double t_mid = 0.5 * r.plan.duration();
  model::World w = prob.world;
  model::Ellipsoid blocker;
  blocker.center_world = r.plan.stateAt(t_mid).head<3>();
  blocker.semi_axes = Vec3::Constant(0.05);
  w.obstacles.push_back(blocker);
  planner.setWorld(w);
  EXPECT_EQ(planner.checkPlan(r.plan, 0.0), MotionCheck::kCollision);
  EXPECT_EQ(planner.checkPlan(r.plan, t_mid + 10.0), MotionCheck::kValid);  // already flown past it
}

TEST(Settings, LoadsShippedFileAndNamesBadField) {
  const GlobalPlannerSettings s = defaultSettings();
  EXPECT_EQ(s.primitive_forces_world.size(), 7u);
  EXPECT_DOUBLE_EQ(s.primitive_duration_s, 2.0);
  EXPECT_EQ(s.algorithm, Algorithm::kRattle);
  const std::string bad = "/tmp/rattle_global_planner_bad_settings.yaml";
  {
    YAML::Node n = YAML::LoadFile(sourcePath("config/global_planner.yaml"));
    n["planner"]["goal_bias"] = 1.5;
    std::ofstream(bad) << n;
  }
  try {
    GlobalPlannerSettings::load(bad);
    FAIL() << "expected a ConfigError";
  } catch (const model::ConfigError& e) {
    EXPECT_EQ(e.field(), "planner.goal_bias");
    EXPECT_EQ(e.file(), bad);
  }
  // Primitive forces are derived, never written: the old list is refused by name, the fraction checked.
  for (const std::string edit : {"forces_world", "fraction_high", "fraction_nan"}) {
    YAML::Node n = YAML::LoadFile(sourcePath("config/global_planner.yaml"));
    if (edit == "forces_world") n["primitives"]["forces_world"] = YAML::Load("[[0.1, 0.0, 0.0]]");
    if (edit == "fraction_high") n["primitives"]["force_fraction"] = 1.5;
    if (edit == "fraction_nan") n["primitives"]["force_fraction"] = YAML::Load(".nan");
    std::ofstream(bad) << n;
    try {
      GlobalPlannerSettings::load(bad);
      FAIL() << "expected a ConfigError for " << edit;
    } catch (const model::ConfigError& e) {
      EXPECT_EQ(e.field(), edit == "forces_world" ? "primitives.forces_world" : "primitives.force_fraction") << e.what();
      EXPECT_EQ(e.file(), bad);
    }
  }
}

TEST(Settings, PrimitivesAreDerivedFromTheExecutableLimit) {
  GlobalPlannerSettings s = GlobalPlannerSettings::load(sourcePath("config/global_planner.yaml"));
  EXPECT_TRUE(s.primitive_forces_world.empty());
  EXPECT_THROW(GlobalPlanner{s}, std::invalid_argument);
  // 0.8 of a 0.07 N executable limit with a converged mass: 0.056 N on each axis.
  s.primitive_force_fraction = 0.8;
  s.setPrimitiveForce(model::primitiveForceMagnitude(Vec3::Constant(0.07), 9.58, 0.0, 2.0, s.primitive_force_fraction));
  ASSERT_EQ(s.primitive_forces_world.size(), 7u);
  EXPECT_TRUE(s.primitive_forces_world[0].isZero(0.0));
  for (size_t i = 1; i < 7; ++i) EXPECT_NEAR(s.primitive_forces_world[i].cwiseAbs().sum(), 0.056, 1e-15);
  EXPECT_THROW(s.setPrimitiveForce(0.0), std::invalid_argument);
}
