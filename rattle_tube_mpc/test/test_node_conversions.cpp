// Message conversions of the node (no roscore): the TubeStatus fields (rattle/Trajectory: rattle_msgs' test).
#include <algorithm>

#include <gtest/gtest.h>
#include <ros/time.h>

#include <cmath>
#include <cstdio>

#include "../node/tube_mpc_conversions.h"
#include "rattle/msgs/conversions.h"

using namespace rattle;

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
