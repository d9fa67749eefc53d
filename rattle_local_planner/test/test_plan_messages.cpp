// The local planner node's conversions (node/local_plan_messages.cpp): plan rows at t0 + k dt with
// the world force R(q_k) F_k and the body torque (zero input at the last node), the info message's
// fields, and the markers' colour per source and one point per row.
#include <gtest/gtest.h>

#include <cmath>

#include "../node/local_plan_messages.h"
#include "rattle/mission/glue.h"
#include "rattle/model/rigid_body.h"
#include "rattle/msgs/trajectory_msg.h"

using rattle::local_planner::LocalPlan;
using rattle::local_planner::PlanRequest;
using rattle::local_planner::PlanStatus;
using rattle::model::Vec3;
namespace lpn = rattle::local_planner_node;

namespace {

// A three-node plan turned about z by 90 degrees at node 1.
LocalPlan threeNodePlan() {
  LocalPlan p;
  p.status = PlanStatus::kSolved;
  p.t0_s = 10.0;
  p.dt_s = 0.3;
  const Eigen::Quaterniond q0 = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond q1(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  p.x = {rattle::model::makeState(Vec3(1, 2, 3), Vec3(0.01, 0, 0), q0, Vec3(0, 0, 0.02)),
         rattle::model::makeState(Vec3(1.1, 2, 3), Vec3(0.02, 0, 0), q1, Vec3::Zero()),
         rattle::model::makeState(Vec3(1.2, 2, 3), Vec3::Zero(), q1, Vec3::Zero())};
  rattle::model::Input u0, u1;
  u0 << 0.1, 0.0, 0.0, 0.001, 0.002, 0.003;
  u1 << 0.1, 0.0, 0.0, 0.0, 0.0, -0.004;
  p.u = {u0, u1};
  p.fisher_diag << 1, 2, 3, 4;
  p.gamma << 50, 20, 20, 20;
  p.predicted_variance << 0.1, 0.2, 0.3, 0.4;
  p.solve_time_s = 0.25;
  p.iterations = 17;
  p.kkt_error = 1e-9;
  p.objective = 3.5;
  p.warm_started = true;
  p.message = "Ipopt return status 0";
  return p;
}

}  // namespace

TEST(LocalPlanMessages, InfoCarriesThePlanAndThePrior) {
  const LocalPlan plan = threeNodePlan();
  PlanRequest req;
  req.covariance = Eigen::Vector4d(15, 0.005, 0.006, 0.007).asDiagonal();
  const rattle::Trajectory out = rattle::msgs::toMsg(rattle::mission::fromLocalPlan(plan), plan.t0_s, "world", "local", 7);
  const rattle::LocalPlanInfo info = lpn::infoMsg(plan, req, out);
  EXPECT_EQ(info.plan_id, 7u);
  EXPECT_EQ(info.source, "local");
  EXPECT_EQ(info.header.frame_id, "world");
  EXPECT_EQ(info.status, "solved");
  EXPECT_EQ(info.message, plan.message);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(info.fisher_diag[i], plan.fisher_diag(i));
    EXPECT_EQ(info.gamma[i], plan.gamma(i));
    EXPECT_EQ(info.prior_variance[i], req.covariance(i, i));
    EXPECT_EQ(info.predicted_variance[i], plan.predicted_variance(i));
  }
  EXPECT_NEAR(info.solve_time_ms, 250.0, 1e-9);
  EXPECT_EQ(info.iterations, 17u);
  EXPECT_EQ(info.kkt_error, 1e-9);
  EXPECT_EQ(info.objective, 3.5);
  EXPECT_TRUE(info.warm_started);
}

TEST(LocalPlanMessages, MarkersColourTheSourceAndShowEveryRow) {
  const LocalPlan plan = threeNodePlan();
  for (const char* source : {"local", "fallback"}) {
    const rattle::Trajectory out = rattle::msgs::toMsg(rattle::mission::fromLocalPlan(plan), plan.t0_s, "world", source, 1);
    const visualization_msgs::MarkerArray m = lpn::planMarkers(out);
    ASSERT_EQ(m.markers.size(), 2u);
    EXPECT_EQ(m.markers[0].type, visualization_msgs::Marker::LINE_STRIP);
    EXPECT_EQ(m.markers[1].type, visualization_msgs::Marker::SPHERE_LIST);
    EXPECT_EQ(m.markers[0].points.size(), 3u);
    EXPECT_EQ(m.markers[1].points.size(), 3u);
    EXPECT_NEAR(m.markers[0].points[2].x, 1.2, 1e-12);
    const bool local = std::string(source) == "local";
    EXPECT_EQ(m.markers[0].color.g > m.markers[0].color.r, local) << source;
  }
}
