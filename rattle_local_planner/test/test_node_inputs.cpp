// The local planner node's input checks and solve request (node/local_planner_inputs.cpp): each
// refused message says why and leaves the stored value alone; a plan without attitude holds the
// robot's; the request carries the snapshot with the tube's extents as margin.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "../node/local_planner_inputs.h"
#include "rattle/model/rigid_body.h"
#include "rattle/msgs/conversions.h"
#include "rattle/msgs/trajectory_msg.h"

using rattle::model::Vec3;
namespace lpn = rattle::local_planner_node;
namespace model = rattle::model;
namespace msgs = rattle::msgs;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

model::State stateAt(const Vec3& r, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return model::makeState(r, Vec3(0.01, 0, 0), q, Vec3::Zero());
}

// A straight 10 s plan from t0 along x, with attitude or (translational) without.
rattle::Trajectory planMsg(double t0, bool with_attitude, const std::string& frame = "world") {
  model::Trajectory tr;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
  for (int k = 0; k <= 10; ++k) {
    model::TrajectoryPoint p;
    p.t_s = t0 + k;
    p.r_world = Vec3(0.01 * k, 0, 0);
    p.v_world = Vec3(0.01, 0, 0);
    p.q_world_body = q;
    tr.add(p);
  }
  return msgs::toMsg(tr, t0, frame, "global", 3, with_attitude);
}

}  // namespace

TEST(LocalPlannerInputs, OdometryNeedsFiniteValuesTheWorldFrameAndAUnitQuaternion) {
  nav_msgs::Odometry m = msgs::toOdometry(stateAt(Vec3(1, 2, 3)), ros::Time(5.0), "world", "body");
  EXPECT_EQ(lpn::checkOdometry(m, "world"), "");
  EXPECT_EQ(lpn::checkOdometry(m, "map"), "frame 'world', expected 'map'");
  nav_msgs::Odometry bad = m;
  bad.twist.twist.linear.y = kNaN;
  EXPECT_EQ(lpn::checkOdometry(bad, "world"), "non-finite value");
  bad = m;
  bad.pose.pose.orientation.w = 0.5;  // |q| != 1
  EXPECT_EQ(lpn::checkOdometry(bad, "world"), "orientation is not a unit quaternion");
}

TEST(LocalPlannerInputs, EstimateIsRefusedWithItsReasonAndTheOldValueStays) {
  const model::Theta theta(9.6, 0.15, 0.14, 0.16);
  const model::Mat4 P = model::Theta(1.0, 1e-4, 1e-4, 1e-4).asDiagonal();
  model::Theta got_theta = model::Theta::Constant(-1.0);
  model::Mat4 got_P = model::Mat4::Zero();
  EXPECT_EQ(lpn::checkEstimate(msgs::toMsg(theta, P, ros::Time(1.0)), &got_theta, &got_P), "");
  EXPECT_EQ(got_theta, theta);
  EXPECT_EQ(got_P, P);

  const model::Theta kept = got_theta;
  struct Case {
    model::Theta theta;
    model::Mat4 P;
    const char* why;
  };
  model::Mat4 asym = P, indefinite = P, nan_P = P;
  asym(0, 1) = 0.5;
  indefinite(2, 2) = -1e-4;
  nan_P(3, 3) = kNaN;
  const Case cases[] = {{model::Theta(0.0, 0.15, 0.14, 0.16), P, "non-positive mass or inertia"},
                        {theta, asym, "covariance is not symmetric"},
                        {theta, indefinite, "covariance is not positive definite"},
                        {theta, nan_P, "non-finite value (NaN estimate)"}};
  for (const Case& c : cases) {
    model::Theta th = kept;
    model::Mat4 cov = P;
    EXPECT_EQ(lpn::checkEstimate(msgs::toMsg(c.theta, c.P, ros::Time(1.0)), &th, &cov), c.why);
    EXPECT_EQ(th, kept) << c.why;
    EXPECT_EQ(cov, P) << c.why;
  }
}

TEST(LocalPlannerInputs, ObstaclesInAnotherFrameOrInvalidAreRefusedWhole) {
  model::Ellipsoid a;
  a.id = "wall";
  a.center_world = Vec3(1, 0, 0);
  a.semi_axes = Vec3(0.5, 0.05, 2.0);
  model::Ellipsoid b = a;
  b.id = "astronaut";
  rattle::EllipsoidObstacleArray m;
  m.header.frame_id = "world";
  m.obstacles = {msgs::toMsg(a), msgs::toMsg(b)};
  std::vector<model::Ellipsoid> got;
  EXPECT_EQ(lpn::checkObstacles(m, "world", &got), "");
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[1].id, "astronaut");
  EXPECT_NEAR((got[0].semi_axes - a.semi_axes).norm(), 0.0, 1e-12);

  std::vector<model::Ellipsoid> kept = got;
  EXPECT_EQ(lpn::checkObstacles(m, "map", &kept), "frame 'world', expected 'map'");
  EXPECT_EQ(kept.size(), 2u);
  m.obstacles[1].semi_axes.y = -0.1;
  const std::string why = lpn::checkObstacles(m, "world", &kept);
  EXPECT_EQ(why.rfind("obstacle 'astronaut': ", 0), 0u) << why;
  EXPECT_EQ(kept.size(), 2u);
  EXPECT_NEAR(kept[1].semi_axes.y(), 0.05, 1e-12);  // nothing of the refused set is stored
}

TEST(LocalPlannerInputs, GlobalPlanMustBeCurrentInTheWorldFrameAndParse) {
  lpn::GlobalPlan g;
  EXPECT_EQ(lpn::checkGlobalPlan(planMsg(100.0, true), "world", 105.0, &g), "");
  EXPECT_TRUE(g.has_attitude);
  ASSERT_EQ(g.ref.size(), 11u);
  EXPECT_DOUBLE_EQ(g.ref.startTime(), 100.0);
  EXPECT_EQ(g.msg.plan_id, 3u);
  EXPECT_EQ(g.trajectory.size(), 11u);

  lpn::GlobalPlan other;
  EXPECT_EQ(lpn::checkGlobalPlan(rattle::Trajectory(), "world", 105.0, &other), "empty plan");
  EXPECT_EQ(lpn::checkGlobalPlan(planMsg(100.0, true, "map"), "world", 105.0, &other),
            "frame 'map', expected 'world'");
  EXPECT_EQ(lpn::checkGlobalPlan(planMsg(100.0, true), "world", 110.5, &other),
            "plan ended before now (0.500000 s ago)");
  EXPECT_EQ(lpn::checkGlobalPlan(planMsg(100.0, true), "world", 100.0 - msgs::kPlanFutureS - 0.5, &other),
            "plan starts too far in the future (10.500000 s)");
  EXPECT_EQ(lpn::checkGlobalPlan(planMsg(100.0, true), "world", 100.0 - msgs::kPlanFutureS + 0.5, &other), "");
  rattle::Trajectory broken = planMsg(100.0, true);
  broken.points[4].position.x = kNaN;
  lpn::GlobalPlan untouched;
  EXPECT_NE(lpn::checkGlobalPlan(broken, "world", 105.0, &untouched), "");
  EXPECT_TRUE(untouched.ref.empty());
}

TEST(LocalPlannerInputs, PlanWithoutAttitudeHoldsTheRobotsAttitude) {
  lpn::GlobalPlan with, without;
  ASSERT_EQ(lpn::checkGlobalPlan(planMsg(100.0, true), "world", 105.0, &with), "");
  ASSERT_EQ(lpn::checkGlobalPlan(planMsg(100.0, false), "world", 105.0, &without), "");
  EXPECT_FALSE(without.has_attitude);
  const Eigen::Quaterniond q_robot(Eigen::AngleAxisd(-1.0, Vec3::UnitX()));
  const model::State x0 = stateAt(Vec3(0, 0, 0), q_robot);

  const auto ref_with = lpn::solveReference(with, x0);
  const auto ref_without = lpn::solveReference(without, x0);
  ASSERT_EQ(ref_with.size(), 11u);
  ASSERT_EQ(ref_without.size(), 11u);
  const Eigen::Quaterniond q_plan(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
  for (size_t i = 0; i < ref_with.size(); ++i) {
    EXPECT_LT(model::quatFromState(ref_with.states()[i]).angularDistance(q_plan), 1e-9);
    EXPECT_LT(model::quatFromState(ref_without.states()[i]).angularDistance(q_robot), 1e-9);
    // The translation is the plan's either way.
    EXPECT_NEAR((ref_without.states()[i].segment<6>(model::kPos) - ref_with.states()[i].segment<6>(model::kPos)).norm(),
                0.0, 1e-12);
    EXPECT_DOUBLE_EQ(ref_without.times()[i], ref_with.times()[i]);
  }
}

TEST(LocalPlannerInputs, RequestCarriesTheSnapshotWithTheTubeExtentsAsMargin) {
  auto g = std::make_shared<lpn::GlobalPlan>();
  ASSERT_EQ(lpn::checkGlobalPlan(planMsg(100.0, true), "world", 105.0, g.get()), "");
  lpn::Snapshot s;
  s.global = g;
  s.x0 = stateAt(Vec3(0.5, 0, 0));
  s.stamp = ros::Time(104.25);
  s.theta = model::Theta(9.6, 0.15, 0.14, 0.16);
  s.covariance = model::Theta(1.0, 1e-4, 1e-4, 1e-4).asDiagonal();
  s.world.frame_id = "world";
  s.world.bounds.min = Vec3(-1, -1, -1);
  s.world.bounds.max = Vec3(1, 1, 1);
  s.world.robot_radius = 0.16;
  s.tube_extent_world = Vec3(0.02, 0.03, 0.04);
  s.motion_tracked_s = 30.0;
  s.force_max_world = Vec3(0.3, 0.3, 0.2);
  const auto ref = lpn::solveReference(*g, s.x0);
  const rattle::local_planner::PlanRequest req = lpn::planRequest(s, &ref);
  EXPECT_DOUBLE_EQ(req.t0_s, 104.25);
  EXPECT_EQ(req.x0, s.x0);
  EXPECT_EQ(req.theta_hat, s.theta);
  EXPECT_EQ(req.covariance, s.covariance);
  EXPECT_EQ(req.reference, &ref);
  EXPECT_DOUBLE_EQ(req.motion_tracked_s, 30.0);
  ASSERT_TRUE(req.force_max_world.has_value());
  EXPECT_EQ(*req.force_max_world, *s.force_max_world);
  // The tube's extents are margin (the glue's robust world): a larger sphere, bounds moved in.
  EXPECT_EQ(req.world.frame_id, "world");
  EXPECT_NEAR(req.world.robot_radius, 0.16 + s.tube_extent_world.norm(), 1e-12);
  EXPECT_NEAR(req.world.bounds.max.x(), 1.0 - 0.02, 1e-12);
  EXPECT_NEAR(req.world.bounds.min.z(), -1.0 + 0.04, 1e-12);
  s.force_max_world.reset();
  EXPECT_FALSE(lpn::planRequest(s, &ref).force_max_world.has_value());
}
