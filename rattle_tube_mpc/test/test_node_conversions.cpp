// Message conversions of the node (no roscore): Trajectory -> Plan and the TubeStatus fields.
#include <algorithm>

#include <gtest/gtest.h>
#include <ros/time.h>

#include <cmath>
#include <cstdio>

#include "../node/tube_mpc_conversions.h"
#include "rattle/msgs/conversions.h"

using namespace rattle;

namespace {

rattle::Trajectory makeTrajectory(double stamp_s, int rows, bool with_attitude) {
  rattle::Trajectory m;
  m.header.stamp = ros::Time(stamp_s);
  m.header.frame_id = "world";
  for (int i = 0; i < rows; ++i) {
    rattle::TrajectoryPoint p;
    p.time_from_start = ros::Duration(0.3 * i);
    p.position = msgs::toPointMsg(model::Vec3(10.8, -9.6 + 0.01 * i, 4.8));
    p.velocity = msgs::toMsg(model::Vec3(0.0, 0.01 / 0.3, 0.0));
    if (with_attitude) p.orientation = msgs::toMsg(Eigen::Quaterniond(0.7071068, 0, 0, -0.7071068));
    p.force_world = msgs::toMsg(model::Vec3(0.0, 0.001 * i, 0.0));
    m.points.push_back(p);
  }
  return m;
}

}  // namespace

TEST(NodeConversions, TrajectoryToPlanUsesAbsoluteTimes) {
  tube_mpc::Plan plan;
  std::string why;
  const Eigen::Quaterniond hold(Eigen::AngleAxisd(0.3, model::Vec3::UnitZ()));
  ASSERT_TRUE(tube_mpc_node::fromMsg(makeTrajectory(100.0, 5, false), hold, &plan, &why)) << why;
  ASSERT_EQ(plan.points.size(), 5u);
  EXPECT_DOUBLE_EQ(plan.startTime(), 100.0);
  EXPECT_NEAR(plan.endTime(), 101.2, 1e-9);
  EXPECT_NEAR(plan.points[3].r_world.y(), -9.57, 1e-12);
  EXPECT_NEAR(plan.points[2].force_world.y(), 0.002, 1e-15);
  EXPECT_TRUE(plan.points[0].q_world_body.isApprox(hold));  // translational plan: hold attitude

  ASSERT_TRUE(tube_mpc_node::fromMsg(makeTrajectory(5.0, 3, true), hold, &plan, &why));
  EXPECT_NEAR(plan.points[1].q_world_body.z(), -0.7071068, 1e-6);

  rattle::Trajectory bad = makeTrajectory(5.0, 3, true);
  bad.points[2].time_from_start = ros::Duration(0.1);
  EXPECT_FALSE(tube_mpc_node::fromMsg(bad, hold, &plan, &why));
  bad = makeTrajectory(5.0, 3, true);
  bad.points[1].orientation.w = 3.0;
  EXPECT_FALSE(tube_mpc_node::fromMsg(bad, hold, &plan, &why));
  EXPECT_FALSE(tube_mpc_node::fromMsg(rattle::Trajectory(), hold, &plan, &why));
}

TEST(NodeConversions, StatusCarriesTheTube) {
  const tube_mpc::TubeMpcSettings s =
      tube_mpc::TubeMpcSettings::load(std::string(RATTLE_SOURCE_DIR) + "/config/tube_mpc.yaml");
  tube_mpc::TubeMpc mpc(s, tube_mpc::worldForceLimit(s, model::Vec3::Constant(0.15)));
  mpc.offerEstimate(0.0, 9.6, 0.04);
  const tube_mpc::StepResult r =
      mpc.step(0.0, model::TransState::Zero(), tube_mpc::Reference::hold(model::Vec3(0.1, 0, 0), s.horizon_steps));
  rattle::TubeStatus st;
  tube_mpc_node::fillTube(mpc.model(), s, &st);
  tube_mpc_node::fillStep(r, &st);
  for (int a = 0; a < 3; ++a) {
    const tube_mpc::AxisTube& t = mpc.model().axis[a];
    EXPECT_EQ(st.k_position[a], t.lqr.K(0));
    EXPECT_EQ(st.input_tightening[a], t.tightening_N);
    EXPECT_EQ(st.mrpi_terms[a], t.mrpi.s);
    // Z's polygon, simplified: a subset of its vertices, and every vertex of Z within 1e-3 of the
    // extent of the simplified polygon.
    const auto& full = t.polygon.vertices;
    const size_t n = st.z_polygon[a].position.size();
    ASSERT_EQ(st.z_polygon[a].velocity.size(), n);
    EXPECT_GE(n, 4u);
    EXPECT_LE(n, full.size());
    std::printf("axis %d: Z has %zu vertices, %zu published\n", a, full.size(), n);
    Eigen::Vector2d lo = full.front(), hi = full.front();
    for (const auto& p : full) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Eigen::Vector2d scale = hi - lo;
    std::vector<Eigen::Vector2d> simp;
    for (size_t i = 0; i < n; ++i) {
      simp.emplace_back(st.z_polygon[a].position[i], st.z_polygon[a].velocity[i]);
      bool found = false;
      for (const auto& p : full) found = found || (p - simp.back()).norm() == 0.0;
      EXPECT_TRUE(found) << "vertex " << i << " of axis " << a << " is not a vertex of Z";
    }
    for (const auto& p : full) {
      // Distance (in extent-normalised coordinates) from p to the simplified polygon's boundary.
      double best = 1e9;
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d q0 = simp[i].cwiseQuotient(scale), q1 = simp[(i + 1) % n].cwiseQuotient(scale);
        const Eigen::Vector2d x = p.cwiseQuotient(scale);
        const double u = std::clamp((x - q0).dot(q1 - q0) / std::max((q1 - q0).squaredNorm(), 1e-300), 0.0, 1.0);
        best = std::min(best, (q0 + u * (q1 - q0) - x).norm());
      }
      EXPECT_LT(best, 1.0e-3 + 1e-12);
    }
  }
  EXPECT_EQ(st.force.x, r.force_world.x());
  EXPECT_EQ(st.mass_hat, 9.6);
  const rattle::Trajectory nom = tube_mpc_node::nominalToMsg(r, s.dt_s, ros::Time(1.0), "world", 7);
  ASSERT_EQ(static_cast<int>(nom.points.size()), s.horizon_steps + 1);
  EXPECT_NEAR(nom.points.back().time_from_start.toSec(), s.horizon_steps * s.dt_s, 1e-9);
  EXPECT_EQ(nom.plan_id, 7u);
  const auto markers = tube_mpc_node::tubeMarkers(r, mpc.model(), ros::Time(1.0), "world");
  EXPECT_EQ(markers.markers.size(), 3u);
}
