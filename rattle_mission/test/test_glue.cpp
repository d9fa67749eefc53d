// The flight loop's glue: conversions to the one trajectory type, the fallback segment, the
// reference choice, the wrench composition and the robust world.
#include <gtest/gtest.h>

#include <cmath>

#include "rattle/global_planner/plan.h"
#include "rattle/mission/glue.h"
#include "rattle/model/rigid_body.h"
#include "rattle/tube_mpc/plan.h"

using namespace rattle;
using model::Vec3;

namespace {
const Eigen::Quaterniond kYaw90(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitZ()));

global_planner::Plan twoPrimitives() {
  global_planner::Plan p;
  p.mass_kg = 9.58;
  global_planner::PlanRow a, b, c;
  a.t_s = 0.0;
  a.r_world = Vec3(1, 2, 3);
  a.F_world = Vec3(0.05, 0, 0);
  const model::TransState x0 = (model::TransState() << a.r_world, a.v_world).finished();
  const model::TransState x1 = global_planner::propagateDoubleIntegrator(x0, a.F_world, p.mass_kg, 2.0);
  b.t_s = 2.0;
  b.r_world = x1.head<3>();
  b.v_world = x1.tail<3>();
  b.F_world = Vec3(0, -0.05, 0);
  const model::TransState x2 = global_planner::propagateDoubleIntegrator(x1, b.F_world, p.mass_kg, 2.0);
  c.t_s = 4.0;
  c.r_world = x2.head<3>();
  c.v_world = x2.tail<3>();
  p.rows = {a, b, c};
  return p;
}
}  // namespace

// One interpolation rule: between the rows of a constant-force primitive, the trajectory's Hermite
// position equals the double integrator's closed form (exact for quadratics).
TEST(Glue, GlobalPlanSampledByTheOneRuleIsExactOnPrimitives) {
  const global_planner::Plan gp = twoPrimitives();
  const model::Trajectory tr = mission::fromGlobalPlan(gp, 100.0, kYaw90);
  ASSERT_EQ(tr.size(), 3u);
  for (double t = 0.0; t <= 4.0; t += 0.137) {
    const model::TrajectoryPoint p = model::sampleTrajectory(tr, 100.0 + t);
    const model::TransState x = gp.stateAt(t);
    EXPECT_LT((p.r_world - x.head<3>()).norm(), 1e-12) << t;
    EXPECT_LT((p.v_world - x.tail<3>()).norm(), 1e-12) << t;
    EXPECT_LT((p.force_world - gp.rows[gp.rowAt(t)].F_world).norm(), 1e-15) << t;
    EXPECT_NEAR(p.q_world_body.angularDistance(kYaw90), 0.0, 1e-12);
  }
  // The local planner's reference samples the same rule.
  const local_planner::ReferenceTrajectory ref = mission::toReference(tr);
  for (double t = 0.0; t <= 4.0; t += 0.29) {
    EXPECT_LT((ref.sample(100.0 + t).segment<3>(model::kPos) - gp.stateAt(t).head<3>()).norm(), 1e-12);
  }
}

TEST(Glue, LocalPlanKeepsItsInputsAsHeldWorldForceAndBodyTorque) {
  local_planner::LocalPlan lp;
  lp.t0_s = 10.0;
  lp.dt_s = 0.3;
  for (int k = 0; k <= 3; ++k) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1 * k, Vec3::UnitX()));
    lp.x.push_back(model::makeState(Vec3(k, 0, 0), Vec3(0.01, 0, 0), kYaw90 * q, Vec3(0.01 * k, 0, 0)));
    if (k < 3) lp.u.push_back((model::Input() << 0.1, -0.05, 0.02, 0.001 * k, -0.002, 0.003).finished());
  }
  const model::Trajectory tr = mission::fromLocalPlan(lp);
  ASSERT_EQ(tr.size(), 4u);
  for (int k = 0; k < 3; ++k) {
    const double tk = 10.0 + 0.3 * k;
    const model::TrajectoryPoint mid = model::sampleTrajectory(tr, tk + 0.15);
    const Vec3 f_body = model::quatFromState(lp.x[k]).conjugate() * mid.force_world;
    EXPECT_LT((f_body - lp.u[k].head<3>()).norm(), 1e-12);
    EXPECT_LT((mid.torque_body - lp.u[k].tail<3>()).norm(), 1e-15);
  }
  // After the end: last pose at rest, zero inputs.
  const model::TrajectoryPoint after = model::sampleTrajectory(tr, 20.0);
  EXPECT_EQ(after.torque_body, Vec3::Zero());
  EXPECT_EQ(after.force_world, Vec3::Zero());
  EXPECT_EQ(after.v_world, Vec3::Zero());

  // A plan with its stop: the trajectory carries it past the end, under the plan's stop force.
  lp.stop_duration_s = 2.5;
  lp.stop_force_world = Vec3(-0.04, 0, 0);
  const model::Trajectory stop = mission::fromLocalPlan(lp);
  EXPECT_EQ(stop.stop_duration_s, 2.5);
  EXPECT_EQ(stop.points.back().force_world, lp.stop_force_world);
  const model::TrajectoryPoint braking = model::sampleTrajectory(stop, 10.9 + 1.0);
  EXPECT_EQ(braking.force_world, lp.stop_force_world);
  EXPECT_LT((braking.v_world - Vec3(0.01 * (1.0 - 1.0 / 2.5), 0, 0)).norm(), 1e-15);
  EXPECT_LT((model::sampleTrajectory(stop, 20.0).r_world - Vec3(3.0 + 0.5 * 2.5 * 0.01, 0, 0)).norm(), 1e-12);
}

TEST(Glue, FallbackStartsAtTheGlobalPointNearestTheRobot) {
  const model::Trajectory tr = mission::fromGlobalPlan(twoPrimitives(), 0.0, kYaw90);
  const Vec3 r_on_plan = model::sampleTrajectory(tr, 3.0).r_world;
  const model::Trajectory fb = mission::fallbackSegment(tr, r_on_plan + Vec3(0, 0, 0.001), 50.0, 10, 0.1);
  ASSERT_EQ(fb.size(), 11u);
  EXPECT_DOUBLE_EQ(fb.startTime(), 50.0);
  EXPECT_LT((fb.points.front().r_world - r_on_plan).norm(), 1e-9);
  EXPECT_LT((fb.points[5].r_world - model::sampleTrajectory(tr, 3.5).r_world).norm(), 1e-9);
  EXPECT_TRUE(mission::fallbackSegment(model::Trajectory(), r_on_plan, 0.0, 10, 0.1).empty());
}

TEST(Glue, FallbackCarriesTheGlobalInputsAndHoldsAtTheEnd) {
  const model::Trajectory tr = mission::fromGlobalPlan(twoPrimitives(), 0.0, kYaw90);
  // From the point at t = 1.5 s on the plan (found on a 0.1 s grid): rows 0-3 lie in the first
  // primitive, rows 7-10 in the second whichever grid time is nearest.
  const model::Trajectory fb =
      mission::fallbackSegment(tr, model::sampleTrajectory(tr, 1.5).r_world, 20.0, 10, 0.1);
  ASSERT_EQ(fb.size(), 11u);
  for (size_t k = 0; k < fb.size(); ++k) {
    EXPECT_NEAR(fb.points[k].t_s, 20.0 + 0.1 * k, 1e-12);
    if (k <= 3) {
      EXPECT_LT((fb.points[k].force_world - Vec3(0.05, 0, 0)).norm(), 1e-12) << "row " << k;
    }
    if (k >= 7) {
      EXPECT_LT((fb.points[k].force_world - Vec3(0, -0.05, 0)).norm(), 1e-12) << "row " << k;
    }
    EXPECT_EQ(fb.points[k].torque_body, Vec3::Zero());
    EXPECT_LT(fb.points[k].q_world_body.angularDistance(kYaw90), 1e-12);
  }
  // A robot beyond the end of the plan: the segment holds the last pose at rest, no input.
  const model::TrajectoryPoint end = tr.points.back();
  const model::Trajectory past = mission::fallbackSegment(tr, end.r_world + Vec3(0.5, 0, 0), 30.0, 10, 0.1);
  ASSERT_EQ(past.size(), 11u);
  EXPECT_LT((past.points.front().r_world - end.r_world).norm(), 1e-6);
  for (size_t k = 1; k < past.size(); ++k) {  // row 0 may sit on the grid time just before the end
    const model::TrajectoryPoint& p = past.points[k];
    EXPECT_LT((p.r_world - end.r_world).norm(), 1e-12);
    EXPECT_EQ(p.v_world, Vec3::Zero());
    EXPECT_EQ(p.force_world, Vec3::Zero());
  }
}

TEST(Glue, ReferenceChoiceLocalThenGlobalThenHold) {
  mission::ReferenceSelector sel;
  sel.setHold(Vec3(1, 1, 1), kYaw90);
  mission::ReferenceChoice c = sel.select(5.0);
  EXPECT_EQ(c.mode, mission::ReferenceMode::kHold);
  EXPECT_EQ(c.plan, nullptr);
  EXPECT_EQ(c.hold.r_world, Vec3(1, 1, 1));
  sel.setGlobalPlan(mission::fromGlobalPlan(twoPrimitives(), 10.0, kYaw90));
  EXPECT_EQ(sel.select(11.0).mode, mission::ReferenceMode::kGlobal);
  EXPECT_EQ(sel.select(20.0).mode, mission::ReferenceMode::kGlobalEnded);
  sel.setLocalPlan(mission::fallbackSegment(sel.globalPlan(), Vec3(1, 2, 3), 11.0, 10, 0.1));
  EXPECT_EQ(sel.select(11.5).mode, mission::ReferenceMode::kLocal);
  EXPECT_EQ(sel.select(13.0).mode, mission::ReferenceMode::kLocalEnded);  // newest plan is local: it holds
  sel.setGlobalPlan(mission::fromGlobalPlan(twoPrimitives(), 12.0, kYaw90));  // a replan replaces it
  EXPECT_EQ(sel.select(13.0).mode, mission::ReferenceMode::kGlobal);
  // A local plan with a stop past its end: stopping over it, then holding where it rests.
  model::Trajectory with_stop = mission::fallbackSegment(sel.globalPlan(), Vec3(1, 2, 3), 14.0, 10, 0.1);
  with_stop.stop_duration_s = 2.0;
  sel.setLocalPlan(with_stop);
  EXPECT_EQ(sel.select(14.5).mode, mission::ReferenceMode::kLocal);
  EXPECT_EQ(sel.select(15.5).mode, mission::ReferenceMode::kLocalStopping);
  EXPECT_STREQ(mission::toString(sel.select(15.5).mode), "stopping (local plan ended)");
  EXPECT_EQ(sel.select(17.5).mode, mission::ReferenceMode::kLocalEnded);
}

TEST(Glue, WrenchRotatesClipsAndAddsTheTorqueFeedforward) {
  tube_mpc::AttitudeControlGains g;  // wn 0.4 rad/s, zeta 1, norm cap 0.026 N m
  const Vec3 inertia(0.153, 0.143, 0.162);
  mission::WrenchLimits lim;
  lim.force_max_body = Vec3::Constant(0.15);
  lim.torque_max_body = Vec3::Constant(0.015);
  model::TrajectoryPoint ref;
  ref.q_world_body = kYaw90;
  ref.torque_body = Vec3(0.004, -0.003, 0.002);
  // On the reference: the torque is the feed-forward, the force the world force in body axes.
  mission::ComposedWrench w =
      mission::composeWrench(Vec3(0.05, 0.02, 0.0), kYaw90, Vec3::Zero(), ref, g, inertia, lim);
  EXPECT_LT((w.u_body.tail<3>() - ref.torque_body).norm(), 1e-15);
  EXPECT_LT(w.tau_feedback_body.norm(), 1e-15);
  EXPECT_LT((kYaw90 * Vec3(w.u_body.head<3>()) - Vec3(0.05, 0.02, 0.0)).norm(), 1e-15);
  EXPECT_FALSE(w.force_clipped);
  EXPECT_FALSE(w.torque_clipped);
  // Off the reference: a rate error adds damping feedback (2 zeta wn J_zz per rad/s, plus the
  // gyroscopic term, zero for a rate about one principal axis); beyond the limits: clipped, reported.
  ref.torque_body.setZero();
  w = mission::composeWrench(Vec3(0.3, 0.0, 0.0), kYaw90, Vec3(0.0, 0.0, 0.01), ref, g, inertia, lim);
  EXPECT_TRUE(w.force_clipped);
  EXPECT_LE(w.u_body.head<3>().cwiseAbs().maxCoeff(), 0.15 + 1e-15);
  const double kd = 2.0 * g.damping_ratio * g.natural_frequency_radps * inertia(2);
  EXPECT_LT((w.tau_feedback_body - Vec3(0, 0, -kd * 0.01)).norm(), 1e-12);
  ref.torque_body = Vec3(0.02, 0.0, 0.0);
  w = mission::composeWrench(Vec3::Zero(), kYaw90, Vec3::Zero(), ref, g, inertia, lim);
  EXPECT_TRUE(w.torque_clipped);
  EXPECT_NEAR(w.u_body(3), 0.015, 1e-15);
}

TEST(Glue, RobustWorldKeepsTheTubeOutOfObstaclesAndBounds) {
  model::World w;
  w.bounds.min = Vec3(0, 0, 0);
  w.bounds.max = Vec3(1, 2, 3);
  w.robot_radius = 0.15;
  const Vec3 z(0.01, 0.02, 0.02);
  const model::World r = mission::robustWorld(w, z);
  EXPECT_DOUBLE_EQ(r.robot_radius, 0.15 + 0.03);
  EXPECT_LT((r.bounds.min - z).norm(), 1e-15);
  EXPECT_LT((r.bounds.max - (w.bounds.max - z)).norm(), 1e-15);
  // Any point of the Z box around a node that keeps the robust clearance keeps the true one.
  EXPECT_GE(r.robot_radius - z.norm(), w.robot_radius - 1e-15);
  // A tube wider than the bounds leaves a sliver at the centre, never inverted bounds.
  const model::World tight = mission::robustWorld(w, Vec3(0.6, 0.1, 0.1));
  EXPECT_TRUE(tight.bounds.valid());
}
