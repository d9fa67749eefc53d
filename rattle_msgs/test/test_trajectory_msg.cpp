// rattle/Trajectory <-> model::Trajectory (no roscore): the one reader and writer of the message.
#include <gtest/gtest.h>
#include <ros/time.h>

#include "rattle/msgs/conversions.h"
#include "rattle/msgs/trajectory_msg.h"

using namespace rattle;
using model::Vec3;

namespace {

rattle::Trajectory makeTrajectory(double stamp_s, int rows, bool with_attitude) {
  rattle::Trajectory m;
  m.header.stamp = ros::Time(stamp_s);
  m.header.frame_id = "world";
  for (int i = 0; i < rows; ++i) {
    rattle::TrajectoryPoint p;
    p.time_from_start = ros::Duration(0.3 * i);
    p.position = msgs::toPointMsg(Vec3(10.8, -9.6 + 0.01 * i, 4.8));
    p.velocity = msgs::toMsg(Vec3(0.0, 0.01 / 0.3, 0.0));
    if (with_attitude) p.orientation = msgs::toMsg(Eigen::Quaterniond(0.7071068, 0, 0, -0.7071068));
    p.force_world = msgs::toMsg(Vec3(0.0, 0.001 * i, 0.0));
    m.points.push_back(p);
  }
  return m;
}

model::Trajectory makeModelTrajectory(double t0, int rows) {
  model::Trajectory t;
  for (int i = 0; i < rows; ++i) {
    model::TrajectoryPoint p;
    p.t_s = t0 + 0.3 * i;
    p.r_world = Vec3(1.0 + 0.1 * i, -2.0, 0.5 * i);
    p.v_world = Vec3(0.01 * i, 0.02, -0.01);
    p.q_world_body = Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * i, Vec3(1, 2, 3).normalized()));
    p.omega_body = Vec3(0.01, -0.02 * i, 0.03);
    p.force_world = Vec3(0.1, -0.05 * i, 0.02);
    p.torque_body = Vec3(0.001 * i, 0.002, -0.003);
    EXPECT_TRUE(t.add(p));
  }
  return t;
}

}  // namespace

TEST(TrajectoryMsg, ReadsAbsoluteTimesAndGivesRowsWithoutAttitudeTheHeldOne) {
  model::Trajectory plan;
  std::string why;
  bool has_attitude = true;
  const Eigen::Quaterniond hold(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  ASSERT_TRUE(msgs::fromMsg(makeTrajectory(100.0, 5, false), hold, &plan, &why, &has_attitude)) << why;
  EXPECT_FALSE(has_attitude);
  ASSERT_EQ(plan.points.size(), 5u);
  EXPECT_DOUBLE_EQ(plan.startTime(), 100.0);
  EXPECT_NEAR(plan.endTime(), 101.2, 1e-9);
  EXPECT_NEAR(plan.points[3].r_world.y(), -9.57, 1e-12);
  EXPECT_NEAR(plan.points[2].force_world.y(), 0.002, 1e-15);
  EXPECT_TRUE(plan.points[0].q_world_body.isApprox(hold));

  ASSERT_TRUE(msgs::fromMsg(makeTrajectory(5.0, 3, true), hold, &plan, &why, &has_attitude));
  EXPECT_TRUE(has_attitude);
  EXPECT_NEAR(plan.points[1].q_world_body.z(), -0.7071068, 1e-6);
  EXPECT_NEAR(plan.points[1].q_world_body.norm(), 1.0, 1e-15);  // normalised on reading
}

TEST(TrajectoryMsg, DropsASegmentJoinAndRejectsWhatIsInvalid) {
  model::Trajectory plan;
  std::string why;
  const Eigen::Quaterniond hold = Eigen::Quaterniond::Identity();
  rattle::Trajectory join = makeTrajectory(5.0, 4, true);
  join.points[2].time_from_start = join.points[1].time_from_start;  // two segments meet at row 1
  join.points[2].position.x = 99.0;
  ASSERT_TRUE(msgs::fromMsg(join, hold, &plan, &why)) << why;
  ASSERT_EQ(plan.size(), 3u);
  EXPECT_NEAR(plan.points[1].r_world.x(), 10.8, 1e-12);  // the first row at that time is kept

  rattle::Trajectory bad = makeTrajectory(5.0, 3, true);
  bad.points[2].time_from_start = ros::Duration(0.1);  // goes back
  EXPECT_FALSE(msgs::fromMsg(bad, hold, &plan, &why));
  bad = makeTrajectory(5.0, 3, true);
  bad.points[1].orientation.w = 3.0;  // neither zero nor unit
  EXPECT_FALSE(msgs::fromMsg(bad, hold, &plan, &why));
  EXPECT_NE(why.find("unit quaternion"), std::string::npos) << why;
  bad = makeTrajectory(5.0, 3, true);
  const double scale = 1.0 + 2.0 * model::kUnitQuaternionTolerance;
  bad.points[1].orientation.z *= scale;
  bad.points[1].orientation.w *= scale;
  EXPECT_FALSE(msgs::fromMsg(bad, hold, &plan, &why));
  bad = makeTrajectory(5.0, 3, true);
  bad.points[0].velocity.x = std::nan("");
  EXPECT_FALSE(msgs::fromMsg(bad, hold, &plan, &why));
  EXPECT_FALSE(msgs::fromMsg(rattle::Trajectory(), hold, &plan, &why));
  bad = makeTrajectory(5.0, 3, true);
  bad.stop_duration = -0.5;
  EXPECT_FALSE(msgs::fromMsg(bad, hold, &plan, &why));
  EXPECT_NE(why.find("stop_duration"), std::string::npos) << why;
}

TEST(TrajectoryMsg, RoundTripsTheTrajectory) {
  model::Trajectory t = makeModelTrajectory(42.0, 6);
  t.stop_duration_s = 7.5;
  const rattle::Trajectory m = msgs::toMsg(t, 42.0, "world", "local", 7);
  EXPECT_EQ(m.stop_duration, 7.5);
  EXPECT_EQ(m.source, "local");
  EXPECT_EQ(m.plan_id, 7u);
  EXPECT_EQ(m.header.frame_id, "world");
  ASSERT_EQ(m.points.size(), 6u);
  EXPECT_NEAR(m.points[4].time_from_start.toSec(), 1.2, 1e-9);
  // force_body is the world force in body axes.
  const Eigen::Quaterniond q3 = t.points[3].q_world_body;
  EXPECT_LT((q3 * msgs::fromMsg(m.points[3].force_body) - t.points[3].force_world).norm(), 1e-12);

  model::Trajectory back;
  std::string why;
  bool has_attitude = false;
  ASSERT_TRUE(msgs::fromMsg(m, Eigen::Quaterniond::Identity(), &back, &why, &has_attitude)) << why;
  EXPECT_TRUE(has_attitude);
  EXPECT_EQ(back.stop_duration_s, 7.5);
  ASSERT_EQ(back.size(), t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    const auto& a = t.points[i];
    const auto& b = back.points[i];
    EXPECT_NEAR(a.t_s, b.t_s, 1e-9);  // ros::Time keeps nanoseconds
    EXPECT_LT((a.r_world - b.r_world).norm(), 1e-15);
    EXPECT_LT((a.v_world - b.v_world).norm(), 1e-15);
    EXPECT_LT(a.q_world_body.angularDistance(b.q_world_body), 1e-12);
    EXPECT_LT((a.omega_body - b.omega_body).norm(), 1e-15);
    EXPECT_LT((a.force_world - b.force_world).norm(), 1e-15);
    EXPECT_LT((a.torque_body - b.torque_body).norm(), 1e-15);
  }

  // Without attitude every row carries the zero quaternion and no body force; reading gives the held one.
  const rattle::Trajectory translational = msgs::toMsg(t, 42.0, "world", "global", 1, false);
  for (const auto& row : translational.points) {
    EXPECT_EQ(row.orientation.x, 0.0);
    EXPECT_EQ(row.orientation.y, 0.0);
    EXPECT_EQ(row.orientation.z, 0.0);
    EXPECT_EQ(row.orientation.w, 0.0);
    EXPECT_EQ(msgs::fromMsg(row.force_body).norm(), 0.0);
  }
  const Eigen::Quaterniond hold(Eigen::AngleAxisd(-0.4, Vec3::UnitY()));
  ASSERT_TRUE(msgs::fromMsg(translational, hold, &back, &why, &has_attitude)) << why;
  EXPECT_FALSE(has_attitude);
  EXPECT_TRUE(back.points[5].q_world_body.isApprox(hold));
}
