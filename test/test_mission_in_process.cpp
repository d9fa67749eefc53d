// The whole RATTLE loop in one process, no ROS: Simbody plant -> EKF -> global planner ->
// information-aware local planner -> tube MPC + attitude PD -> plant, on the ISS two-wall scenario
// with the estimator's wrong prior, for seeds 1..5 (the seed drives the simulator's process and
// sensor noise and the global planner's sampler). Checks per seed that the mission reaches the goal,
// that the true robot never touches an obstacle and never leaves the world bounds, that the local
// plans are usable, that the estimate converges, and that every new estimate reaches the planners
// and the controller (the tube shrinks as the mass variance falls; the plans use the current mass).
// Prints one line per local plan (status, start-state clearance against the plan's required
// clearance, tracking error of the previous plan) so that a failure can be diagnosed from the log.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <limits>

#include "rattle/estimator/estimator.h"
#include "rattle/estimator/settings.h"
#include "rattle/global_planner/planner.h"
#include "rattle/global_planner/settings.h"
#include "rattle/local_planner/local_planner.h"
#include "rattle/local_planner/settings.h"
#include "rattle/model/limits.h"
#include "rattle/model/scenario.h"
#include "rattle/sim/simulator.h"
#include "rattle/tube_mpc/attitude_pd.h"
#include "rattle/tube_mpc/plan.h"
#include "rattle/tube_mpc/settings.h"
#include "rattle/tube_mpc/tube_mpc.h"

using namespace rattle;
using model::Vec3;

namespace {
const std::string kRoot = RATTLE_SOURCE_DIR;

// A local plan as the tube MPC's plan (world-frame forces).
tube_mpc::Plan toTubePlan(const local_planner::LocalPlan& lp) {
  tube_mpc::Plan p;
  for (size_t k = 0; k < lp.x.size(); ++k) {
    tube_mpc::PlanPoint q;
    q.t_s = lp.t0_s + static_cast<double>(k) * lp.dt_s;
    q.r_world = lp.x[k].segment<3>(model::kPos);
    q.v_world = lp.x[k].segment<3>(model::kVel);
    q.q_world_body = model::quatFromState(lp.x[k]).normalized();
    q.omega_body = lp.x[k].segment<3>(model::kOmega);
    if (k < lp.u.size()) q.force_world = q.q_world_body * Vec3(lp.u[k].head<3>());
    p.points.push_back(q);
  }
  return p;
}
}  // namespace

class MissionInProcess : public ::testing::TestWithParam<unsigned int> {};

TEST_P(MissionInProcess, TwoWallsReachesGoalSafelyLearnsAndFeedsEstimatesForward) {
  const unsigned int seed = GetParam();
  model::Scenario sc = model::Scenario::load(kRoot + "/config/scenarios/iss_two_walls.yaml");
  sc.seed = seed;
  sim::SimSettings simset;
  sim::Simulator sim(sc, simset);

  estimator::EstimatorSettings es = estimator::EstimatorSettings::load(kRoot + "/config/estimator.yaml");
  es.applyScenario(sc);
  estimator::Estimator est(es);

  // Primitives: the robot's default until the plan, then the tube's executable limit (docs/limits.md).
  global_planner::GlobalPlannerSettings gs = global_planner::GlobalPlannerSettings::load(kRoot + "/config/global_planner.yaml");
  gs.setPrimitiveForce(model::primitiveForceMagnitude(model::inscribedWorldForceBox(sc.robot.planning_force_max),
                                                      sc.prior.theta0(0), 0.0, 0.0, gs.primitive_force_fraction));
  global_planner::GlobalPlanner gp(gs);
  gp.setWorld(sc.world);

  local_planner::LocalPlannerSettings ls = local_planner::LocalPlannerSettings::load(kRoot + "/config/local_planner.yaml", sc.robot);
  // The outcome must not depend on this machine's load: the solver budget here is its iteration
  // limit, not the wall clock (the deadline path is tested in the local planner's own tests).
  ls.wall_time_budget_s = 120.0;
  local_planner::LocalPlanner lp(ls);

  const tube_mpc::TubeMpcSettings ts = tube_mpc::TubeMpcSettings::load(kRoot + "/config/tube_mpc.yaml");
  tube_mpc::TubeMpc mpc(ts, tube_mpc::worldForceLimit(ts, sc.robot.planning_force_max));
  tube_mpc::AttitudePdGains pd;
  pd.kp = ts.attitude_kp;
  pd.kd = ts.attitude_kd;
  pd.torque_norm_max = ts.torque_norm_max_Nm;
  mpc.applyEstimate(0.0, sc.prior.theta0(0), sc.prior.variance0(0));
  const double tightening_at_start = mpc.model().axis[0].tightening_N;

  const double dt = 1.0 / simset.sensor_rate_hz;
  const double mission_s = 150.0;
  const Vec3 goal = sc.goal.pose.position_world;
  local_planner::ReferenceTrajectory global_ref;
  tube_mpc::Plan tube_plan;
  bool have_global = false, have_local = false;
  double next_local_s = 0.0, next_mpc_s = 0.0, next_estimate_s = 0.0;
  int local_plans = 0, local_usable = 0;
  double max_bound_excursion = 0.0;
  double global_mass_used = 0.0;
  double min_clearance = std::numeric_limits<double>::infinity();
  bool left_bounds = false;
  Vec3 force_world = Vec3::Zero();
  Eigen::Quaterniond q_ref = sc.start.world_q_body;
  Vec3 omega_ref = Vec3::Zero();
  const Vec3 hold = sc.start.position_world;
  double goal_time = -1.0;

  for (int k = 0; k * dt < mission_s; ++k) {
    const double t = k * dt;
    // Sensors -> estimator (odometry and IMU at 62.5 Hz).
    const sim::SensorSample s = sim.measure();
    estimator::OdomMeasurement zo;
    zo.t = s.t;
    zo.q_world_body = s.q_world_body;
    zo.v_world = s.v_world;
    zo.omega_body = s.omega_body;
    est.addOdometry(zo);
    estimator::ImuMeasurement zi;
    zi.t = s.t;
    zi.omega_body = s.omega_body;
    zi.accel_body = s.accel_body;
    est.addImu(zi);
    model::State x_meas = model::makeState(s.r_world, s.v_world, s.q_world_body, s.omega_body);

    const estimator::EstimateSnapshot snap = est.snapshot();
    if (t >= next_estimate_s) {  // the estimate is published at 10 Hz
      mpc.offerEstimate(t, snap.theta(0), snap.covariance(0, 0));
      next_estimate_s += 0.1;
    }

    // Global plan after the hold, from the measured state with the current mass estimate.
    if (!have_global && t >= sc.hold_before_plan_s) {
      const tube_mpc::TubeModel& tm = mpc.model();
      const Vec3 tightened(tm.axis[0].tightened_force_max_N, tm.axis[1].tightened_force_max_N, tm.axis[2].tightened_force_max_N);
      gp.setPrimitiveForce(model::primitiveForceMagnitude(tightened, tm.mass_hat_kg, tm.mass_sigma_kg, tm.coverage_sigma,
                                                          gs.primitive_force_fraction));
      global_planner::PlanRequest req;
      req.start_world << s.r_world, s.v_world;
      req.goal_position_world = goal;
      req.mass_kg = snap.theta(0);
      req.seed = seed;
      const global_planner::PlanResult res = gp.plan(req);
      ASSERT_TRUE(res.exact()) << res.reason;
      global_mass_used = res.plan.mass_kg;
      for (const auto& row : res.plan.rows) {
        global_ref.add(t + row.t_s, model::makeState(row.r_world, row.v_world, sc.goal.pose.world_q_body, Vec3::Zero()));
      }
      have_global = true;
      next_local_s = t;
    }
    // Local plan at once and every T_l = 12 s, from the current estimate.
    if (have_global && t >= next_local_s) {
      local_planner::PlanRequest req;
      req.t0_s = t;
      req.x0 = x_meas;
      req.theta_hat = snap.theta;
      req.covariance = snap.covariance;
      req.reference = &global_ref;
      req.world = sc.world;
      const tube_mpc::TubeModel& tm = mpc.model();  // what the tube executes now
      req.force_max_world = Vec3(tm.axis[0].tightened_force_max_N, tm.axis[1].tightened_force_max_N, tm.axis[2].tightened_force_max_N);
      const local_planner::LocalPlan plan = lp.plan(req);
      ++local_plans;
      const Vec3 r0 = s.r_world;
      const double track_err = have_local ? (r0 - tube_mpc::samplePlan(tube_plan, t).r_world).norm() : 0.0;
      const Vec3 v0 = s.v_world;
      // Depth inside the bounds (negative: outside) and the speed towards the nearest face.
      const Vec3 in_lo = r0 - sc.world.bounds.min, in_hi = sc.world.bounds.max - r0;
      Eigen::Index i_lo, i_hi;
      const double d_lo = in_lo.minCoeff(&i_lo), d_hi = in_hi.minCoeff(&i_hi);
      const double bound_depth = std::min(d_lo, d_hi);
      const double v_out = d_lo < d_hi ? -v0(i_lo) : v0(i_hi);
      const double global_err = (r0 - global_ref.sample(t).segment<3>(model::kPos)).norm();
      std::printf("seed %u plan %2d t %6.1f: %-19s it %3d %.2f s | x0 clearance %+.4f m (plan needs %.4f; relaxed nodes: %d clearance, %d bounds) "
                  "|v0| %.3f m/s, tracking error %.4f m, to global plan %.3f m, bounds depth %+.3f m (v out %+.3f)\n",
                  seed, local_plans, t, local_planner::toString(plan.status), plan.iterations, plan.solve_time_s,
                  sc.world.clearance(r0), plan.required_clearance_m, plan.relaxed_nodes, plan.relaxed_bound_nodes, v0.norm(), track_err, global_err,
                  bound_depth, v_out);
      if (local_planner::hasPlan(plan.status)) {
        ++local_usable;
        tube_plan = toTubePlan(plan);
        have_local = true;
      }
      next_local_s += 12.0;
    }
    // Tube MPC at 5 Hz.
    if (t >= next_mpc_s) {
      tube_mpc::Reference ref;
      if (have_local) {
        tube_mpc::fillReference(tube_plan, t, ts.dt_s, ts.horizon_steps, &ref);
        const tube_mpc::PlanPoint p = tube_mpc::samplePlan(tube_plan, t);
        q_ref = p.q_world_body;
        omega_ref = p.omega_body;
      } else {
        ref = tube_mpc::Reference::hold(hold, ts.horizon_steps);
      }
      model::TransState xt;
      xt << s.r_world, s.v_world;
      const tube_mpc::StepResult r = mpc.step(t, xt, ref);
      force_world = r.force_world;
      next_mpc_s += ts.dt_s;
    }
    // Wrench at 62.5 Hz: world force into body axes, clipped; attitude PD torque.
    const Eigen::Quaterniond q = s.q_world_body;
    const Vec3 f_body = (q.conjugate() * force_world).cwiseMax(-sc.robot.planning_force_max).cwiseMin(sc.robot.planning_force_max);
    const Vec3 tau = tube_mpc::attitudePdTorque(pd, q, s.omega_body, q_ref, omega_ref);
    model::Input u;
    u << f_body, tau;
    const model::Input applied = sim.applyCommand(u);
    est.addWrench(t, applied);
    sim.step();

    const model::State xt = sim.trueState();
    const Vec3 r_true = xt.segment<3>(model::kPos);
    min_clearance = std::min(min_clearance, sc.world.clearance(r_true));
    left_bounds = left_bounds || !sc.world.bounds.contains(r_true);
    const Vec3 below = sc.world.bounds.min - r_true, above = r_true - sc.world.bounds.max;
    max_bound_excursion = std::max({max_bound_excursion, below.maxCoeff(), above.maxCoeff()});
    if (goal_time < 0.0 && (r_true - goal).norm() <= sc.goal.position_tolerance) goal_time = t;
  }
  est.flush();
  const estimator::EstimateSnapshot fin = est.snapshot();
  const model::Theta truth = sc.robot.params.theta();
  std::printf("mission seed %u: goal at %.1f s, min clearance %.4f m, max bound excursion %.4f m, %d/%d local plans "
              "usable\n",
              seed, goal_time, min_clearance, max_bound_excursion, local_usable, local_plans);
  std::printf("estimate: m %.4f (truth %.4f), I [%.4f %.4f %.4f] (truth [%.4f %.4f %.4f])\n", fin.theta(0), truth(0),
              fin.theta(1), fin.theta(2), fin.theta(3), truth(1), truth(2), truth(3));
  std::printf("tube tightening x: %.5f N at the prior -> %.5f N at the end\n", tightening_at_start,
              mpc.model().axis[0].tightening_N);

  EXPECT_GT(goal_time, 0.0) << "goal not reached within " << mission_s << " s";
  EXPECT_GT(min_clearance, 0.0) << "the robot touched an obstacle";
  EXPECT_FALSE(left_bounds) << "the robot left the world bounds by " << max_bound_excursion << " m";
  EXPECT_EQ(local_usable, local_plans) << "local plans without a feasible point";
  // The estimate converged from the wrong prior (15 kg, 0.1 kg m^2).
  EXPECT_LT(std::abs(fin.theta(0) - truth(0)) / truth(0), 0.02);
  for (int i = 1; i < 4; ++i) EXPECT_LT(std::abs(fin.theta(i) - truth(i)) / truth(i), 0.10) << "inertia " << i;
  // Estimates flowed forward: the global plan used the estimate at 20 s (not the 15 kg prior), and
  // the tube built from the latest estimate is much tighter than the one from the prior.
  EXPECT_LT(std::abs(global_mass_used - truth(0)), 0.5);
  EXPECT_LT(mpc.model().mass_sigma_kg, 0.1);
  EXPECT_LT(mpc.model().axis[0].tightening_N, 0.5 * tightening_at_start);
}

INSTANTIATE_TEST_SUITE_P(Seeds, MissionInProcess, ::testing::Values(1u, 2u, 3u, 4u, 5u));
