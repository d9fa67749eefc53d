// Overlapping replans: the replan settings (one period for the node and the runner, validated
// against the horizon), the start rule, and a plan switch flown with the real local planner and
// tube MPC: the controller's reference and force stay continuous across a switch to a plan that
// starts at the current plan's state, and the same check sees the jump of a plan started off it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <vector>

#include "rattle/estimator/settings.h"
#include "rattle/global_planner/plan.h"
#include "rattle/local_planner/local_planner.h"
#include "rattle/local_planner/settings.h"
#include "rattle/mission/glue.h"
#include "rattle/mission/replan.h"
#include "rattle/model/scenario.h"
#include "rattle/tube_mpc/plan.h"
#include "rattle/tube_mpc/settings.h"
#include "rattle/tube_mpc/tube_mpc.h"

using namespace rattle;
using model::Vec3;

namespace {
const std::string kRoot = RATTLE_SOURCE_DIR;
const std::string kPlannerFile = kRoot + "/config/local_planner.yaml";

/// A global plan from the scenario's start towards its goal: push, coast, brake (world forces).
global_planner::Plan shortGlobalPlan(const model::Scenario& sc) {
  const Vec3 dir = (sc.goal.pose.position_world - sc.start.position_world).normalized();
  global_planner::Plan p;
  p.mass_kg = sc.robot.params.mass;
  const double f = 0.02, push = 5.0, coast = 10.0;
  model::TransState x;
  x << sc.start.position_world, Vec3::Zero();
  double t = 0.0;
  for (const auto& seg : {std::make_pair(f, push), std::make_pair(0.0, coast), std::make_pair(-f, push)}) {
    global_planner::PlanRow row;
    row.t_s = t;
    row.r_world = x.head<3>();
    row.v_world = x.tail<3>();
    row.F_world = seg.first * dir;
    p.rows.push_back(row);
    x = global_planner::propagateDoubleIntegrator(x, row.F_world, p.mass_kg, seg.second);
    t += seg.second;
  }
  global_planner::PlanRow end;
  end.t_s = t;
  end.r_world = x.head<3>();
  end.v_world = x.tail<3>();
  p.rows.push_back(end);
  return p;
}

/// The controller's reference position (its step 0) and the force it applied at one step.
struct ControlSample {
  double t_s;
  Vec3 r_ref;
  Vec3 force;
};

/// The real local planner and tube MPC on the scenario's robot; the plant is its translational
/// motion (the true mass, so the tube has an error to absorb).
class Flight {
 public:
  Flight()
      : sc_(model::Scenario::load(kRoot + "/config/scenarios/iss_two_walls.yaml")),
        lp_settings_(plannerSettings(sc_)),
        lp_(lp_settings_, measurement(sc_)),
        mpc_settings_(mpcSettings(sc_)),
        mpc_(mpc_settings_, mpc_settings_.worldForceLimitForRobot()),
        global_(mission::fromGlobalPlan(shortGlobalPlan(sc_), 0.0, sc_.start.world_q_body)),
        ref_(mission::toReference(global_)) {
    world_ = sc_.world;
    world_.robot_radius = sc_.robot.collision_radius;
    // Mid-mission: the mass known to 5 % (0.3 kg), the tube certified for it.
    mass_hat_ = 0.95 * sc_.robot.params.mass;
    mpc_.applyEstimate(0.0, mass_hat_, mass_var_);
    x_ << sc_.start.position_world, Vec3::Zero();
  }

  double horizon() const { return lp_settings_.horizon_steps * lp_settings_.dt_s; }
  double dt() const { return mpc_settings_.dt_s; }
  model::Vec3 zExtent() const { return mission::tubeReport(mpc_).z_extent_world_m; }

  /// The robot's state as the planner sees it at t (the plan's attitude: the attitude is not flown here).
  model::State estimated(double t, const Vec3& offset = Vec3::Zero()) const {
    const model::TrajectoryPoint p = plan_.empty() ? global_.points.front() : model::sampleTrajectory(plan_, t);
    return model::makeState(x_.head<3>() + offset, x_.tail<3>(), p.q_world_body, p.omega_body);
  }

  /// A local plan made at t from x0; true when solved.
  bool plan(double t, const model::State& x0, model::Trajectory* out) {
    local_planner::PlanRequest req;
    req.t0_s = t;
    req.x0 = x0;
    req.theta_hat = sc_.robot.params.theta();
    req.theta_hat(0) = mass_hat_;
    req.covariance = Eigen::Vector4d(mass_var_, 1e-4, 1e-4, 1e-4).asDiagonal();
    req.reference = &ref_;
    req.world = mission::robustWorld(world_, zExtent());
    req.motion_tracked_s = t;
    const model::TubeReport tube = mission::tubeReport(mpc_);
    if (tube.problem().empty()) req.force_max_world = tube.executable_force_world_N;
    const local_planner::LocalPlan p = lp_.plan(req);
    if (!local_planner::hasPlan(p.status)) return false;
    *out = mission::fromLocalPlan(p);
    return true;
  }

  void setPlan(const model::Trajectory& p) { plan_ = p; }
  const model::Trajectory& currentPlan() const { return plan_; }

  /// One control step at t on the current plan; the plant moves dt on.
  ControlSample step(double t) {
    tube_mpc::Reference ref;
    tube_mpc::fillReference(plan_, t, mpc_settings_.dt_s, mpc_settings_.horizon_steps, &ref);
    const tube_mpc::StepResult r = mpc_.step(t, x_, ref);
    EXPECT_TRUE(r.status == tube_mpc::StepStatus::kOk || r.status == tube_mpc::StepStatus::kQpNotOptimal)
        << tube_mpc::toString(r.status);
    const double m = sc_.robot.params.mass, h = mpc_settings_.dt_s;
    const Vec3 a = r.force_world / m;
    x_.head<3>() += x_.tail<3>() * h + 0.5 * a * h * h;
    x_.tail<3>() += a * h;
    return {t, ref.x_world.col(0).head<3>(), r.force_world};
  }

 private:
  static local_planner::LocalPlannerSettings plannerSettings(const model::Scenario& sc) {
    local_planner::LocalPlannerSettings s = local_planner::LocalPlannerSettings::load(kPlannerFile, sc.robot);
    s.applyScenario(sc);
    s.wall_time_budget_s = 1e6;  // the solver's iterations, not this machine's load, end each solve
    return s;
  }
  static model::MeasurementModel measurement(const model::Scenario& sc) {
    estimator::EstimatorSettings es = estimator::EstimatorSettings::load(kRoot + "/config/estimator.yaml");
    es.applyScenario(sc);
    return es.measurementModel();
  }
  static tube_mpc::TubeMpcSettings mpcSettings(const model::Scenario& sc) {
    tube_mpc::TubeMpcSettings s = tube_mpc::TubeMpcSettings::load(kRoot + "/config/tube_mpc.yaml");
    s.applyScenario(sc);
    return s;
  }

  model::Scenario sc_;
  model::World world_;
  local_planner::LocalPlannerSettings lp_settings_;
  local_planner::LocalPlanner lp_;
  tube_mpc::TubeMpcSettings mpc_settings_;
  tube_mpc::TubeMpc mpc_;
  model::Trajectory global_;
  local_planner::ReferenceTrajectory ref_;
  model::Trajectory plan_;
  model::TransState x_{model::TransState::Zero()};
  double mass_hat_{0.0};
  double mass_var_{0.09};
};

/// What one control step changes along one plan: the largest change of the reference position and
/// of the applied force between consecutive steps of s[from..to).
struct StepChange {
  double r_ref_m{0.0}, force_N{0.0};
};
StepChange largestChange(const std::vector<ControlSample>& s, size_t from, size_t to) {
  StepChange c;
  for (size_t i = from + 1; i < to; ++i) {
    c.r_ref_m = std::max(c.r_ref_m, (s[i].r_ref - s[i - 1].r_ref).norm());
    c.force_N = std::max(c.force_N, (s[i].force - s[i - 1].force).norm());
  }
  return c;
}

/// What one flight with a switch shows.
struct Switch {
  bool solved{false};     ///< both plans solved
  bool from_plan{false};  ///< the second plan started at the first plan's state (replanStart)
  StepChange at_switch;   ///< the change from the last step on the first plan to the first on the second
  StepChange along;       ///< the largest change of one step along either plan (not across the switch)
};

/// Plans at 0 and flies that plan to N dt / 4; there the start rule `plan` picks the
/// second plan's start from the robot's state seen `offset` away; one more second on that plan.
Switch flySwitch(const Vec3& offset) {
  Flight f;
  Switch out;
  model::Trajectory plan;
  if (!f.plan(0.0, f.estimated(0.0), &plan)) return out;
  f.setPlan(plan);
  // An overlapping replan (node.replan_period: N dt / 4): the first plan still has three quarters
  // of its horizon to run. (At the default N dt the first plan has run out at the switch: its inputs
  // end and the next plan's excitation starts, which is no continuity to test.)
  const double t_switch = 0.25 * f.horizon();
  std::vector<ControlSample> s;
  double t = 0.0;
  for (; t < t_switch - 1e-9; t += f.dt()) s.push_back(f.step(t));
  const Vec3 z = f.zExtent();
  const mission::StartState start = mission::replanStart(mission::ReplanStart::kPlan, f.estimated(t_switch, offset),
                                                         &f.currentPlan(), t_switch, &z, 0.0);
  out.from_plan = start.from_plan;
  if (!f.plan(t_switch, start.x0, &plan)) return out;
  out.solved = true;
  f.setPlan(plan);
  const size_t i_switch = s.size();
  for (; t < t_switch + 1.0; t += f.dt()) s.push_back(f.step(t));
  const StepChange before = largestChange(s, 1, i_switch), after = largestChange(s, i_switch, s.size());
  out.along = {std::max(before.r_ref_m, after.r_ref_m), std::max(before.force_N, after.force_N)};
  out.at_switch.r_ref_m = (s[i_switch].r_ref - s[i_switch - 1].r_ref).norm();
  out.at_switch.force_N = (s[i_switch].force - s[i_switch - 1].force).norm();
  std::printf("switch %.0f mm off: reference %.2e m, force %.2e N; one step along the plans: %.2e m, %.2e N\n",
              1e3 * offset.norm(), out.at_switch.r_ref_m, out.at_switch.force_N, out.along.r_ref_m, out.along.force_N);
  return out;
}

/// Continuous: the switch changes the reference and the force by at most what one step changes
/// them along a plan (and a tenth of a millimetre / millinewton of slack for rounding).
bool continuous(const StepChange& at_switch, const StepChange& along) {
  return at_switch.r_ref_m <= along.r_ref_m + 1e-4 && at_switch.force_N <= along.force_N + 1e-3;
}
}  // namespace

TEST(ReplanSettings, OnePeriodWithinTheHorizon) {
  const mission::ReplanSettings s = mission::ReplanSettings::load(kPlannerFile, 12.0);
  EXPECT_GT(s.period_s, 0.0);
  EXPECT_LE(s.period_s, 12.0);
  // A period longer than the horizon stops start-up naming the field.
  try {
    mission::ReplanSettings::load(kPlannerFile, 0.5 * s.period_s);
    FAIL() << "a period longer than the horizon was accepted";
  } catch (const model::ConfigError& e) {
    EXPECT_EQ(e.field(), "node.replan_period") << e.what();
  }
  YAML::Node y = YAML::LoadFile(kPlannerFile);
  y["node"]["replan_start"] = "nearest";
  const std::string file = ::testing::TempDir() + "local_planner_bad_start.yaml";
  {
    std::ofstream out(file);
    out << y;
  }
  try {
    mission::ReplanSettings::load(file, 12.0);
    FAIL() << "an unknown start rule was accepted";
  } catch (const model::ConfigError& e) {
    EXPECT_EQ(e.field(), "node.replan_start") << e.what();
    EXPECT_NE(std::string(e.what()).find("measured"), std::string::npos) << e.what();
  }
}

TEST(ReplanStart, PlanStateInsideTheTubeElseTheEstimate) {
  model::Trajectory plan;
  for (int k = 0; k <= 10; ++k) {
    model::TrajectoryPoint p;
    p.t_s = 10.0 + k;
    p.r_world = Vec3(0.01 * k, 0, 0);
    p.v_world = Vec3(0.01, 0, 0);
    ASSERT_TRUE(plan.add(p));
  }
  const Vec3 z(0.02, 0.02, 0.02);
  model::State x = model::makeState(Vec3(0.05 + 0.015, 0.0, 0.0), Vec3(0.012, 0, 0), Eigen::Quaterniond::Identity(),
                                    Vec3::Zero());
  const mission::StartState in = mission::replanStart(mission::ReplanStart::kPlan, x, &plan, 15.0, &z, 0.0);
  EXPECT_TRUE(in.from_plan);
  EXPECT_NEAR(in.x0(model::kPos), 0.05, 1e-12);
  EXPECT_NEAR(in.x0(model::kVel), 0.01, 1e-12);
  // Outside the tube, no tube, no plan, t0 past the plan, or the measured rule: the estimate.
  const Vec3 small(0.01, 0.01, 0.01);
  EXPECT_FALSE(mission::replanStart(mission::ReplanStart::kPlan, x, &plan, 15.0, &small, 0.0).from_plan);
  EXPECT_FALSE(mission::replanStart(mission::ReplanStart::kPlan, x, &plan, 15.0, nullptr, 1.0).from_plan);
  EXPECT_FALSE(mission::replanStart(mission::ReplanStart::kPlan, x, nullptr, 15.0, &z, 1.0).from_plan);
  EXPECT_FALSE(mission::replanStart(mission::ReplanStart::kPlan, x, &plan, 21.0, &z, 1.0).from_plan);
  const mission::StartState m = mission::replanStart(mission::ReplanStart::kMeasured, x, &plan, 15.0, &z, 1.0);
  EXPECT_FALSE(m.from_plan);
  EXPECT_EQ(m.x0, x);
  // A robot flying the plan late: outside the small tube around the plan at t0, inside it around
  // the plan 0.36 s earlier. Allowed that lag it is on the plan, and the next plan starts at the
  // plan's state at t0; allowed less, it starts from the estimate.
  const model::State late = model::makeState(Vec3(0.0365, 0.0, 0.0), Vec3(0.01, 0, 0),
                                             Eigen::Quaterniond::Identity(), Vec3::Zero());
  EXPECT_FALSE(mission::replanStart(mission::ReplanStart::kPlan, late, &plan, 15.0, &small, 0.0).from_plan);
  const mission::StartState lagged = mission::replanStart(mission::ReplanStart::kPlan, late, &plan, 15.0, &small, 2.0);
  ASSERT_TRUE(lagged.from_plan);
  EXPECT_NEAR(lagged.lag_s, 0.36, 1e-9);  // the least lag in 0.02 s steps with 0.05 - 0.01 lag - 0.0365 <= 0.01
  EXPECT_NEAR(lagged.x0(model::kPos), 0.05, 1e-12);
  EXPECT_FALSE(mission::replanStart(mission::ReplanStart::kPlan, late, &plan, 15.0, &small, 0.2).from_plan);
  // Not before the plan's start: a robot beyond it is not on the plan however late.
  const model::State before = model::makeState(Vec3(-0.2, 0, 0), Vec3::Zero(), Eigen::Quaterniond::Identity(),
                                               Vec3::Zero());
  EXPECT_FALSE(mission::replanStart(mission::ReplanStart::kPlan, before, &plan, 15.0, &z, 10.0).from_plan);
}

// A replan at the period from the current plan's state: the tube MPC switches without a jump; a
// plan started 5 cm off the current one (outside the tube: the start rule takes the estimate)
// makes a jump that the same check sees.
TEST(ReplanSwitch, TubeMpcSwitchesWithoutAJump) {
  const Switch on = flySwitch(Vec3::Zero());
  ASSERT_TRUE(on.solved);
  EXPECT_TRUE(on.from_plan) << "the robot left the tube around its first plan";
  EXPECT_GT(on.along.r_ref_m, 0.0);
  EXPECT_TRUE(continuous(on.at_switch, on.along));

  const Switch off = flySwitch(Vec3(0.0, 0.0, 0.05));
  ASSERT_TRUE(off.solved);
  EXPECT_FALSE(off.from_plan);
  EXPECT_GT(off.at_switch.r_ref_m, 0.04);
  EXPECT_FALSE(continuous(off.at_switch, off.along)) << "a 5 cm jump passed the check";
}
