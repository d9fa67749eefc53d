#include "tube_mpc_conversions.h"

#include <cmath>

#include "rattle/msgs/conversions.h"
#include "rattle/msgs/trajectory_msg.h"

namespace rattle {
namespace tube_mpc_node {

using model::Vec3;

std::vector<Eigen::Vector2d> simplifyConvexPolygon(const std::vector<Eigen::Vector2d>& v, double tolerance) {
  const size_t n = v.size();
  if (n <= 4) return v;
  Eigen::Vector2d lo = v.front(), hi = v.front();
  for (const auto& p : v) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d scale = (hi - lo).cwiseMax(1e-300);
  auto at = [&](size_t i) { return Eigen::Vector2d(v[i % n].cwiseQuotient(scale)); };
  // Distance of every vertex strictly between i and j (cyclic) to the chord (i, j).
  auto chordHolds = [&](size_t i, size_t j) {
    const Eigen::Vector2d a = at(i), d = at(j) - at(i);
    const double len = d.norm();
    for (size_t k = i + 1; k < j; ++k) {
      const Eigen::Vector2d ab = at(k) - a;
      const double dist = len > 0.0 ? std::abs(d.x() * ab.y() - d.y() * ab.x()) / len : ab.norm();
      if (dist >= tolerance) return false;
    }
    return true;
  };
  // Greedy corridor from vertex 0: extend each chord as far as every skipped vertex stays within
  // the tolerance of it, then close the polygon back to vertex 0.
  std::vector<Eigen::Vector2d> out;
  size_t i = 0;
  while (i < n) {
    out.push_back(v[i]);
    size_t j = i + 1;
    while (j + 1 <= n && chordHolds(i, j + 1)) ++j;
    i = j;
  }
  return out.size() >= 3 ? out : v;
}

void fillTube(const tube_mpc::TubeModel& mdl, const tube_mpc::TubeMpcSettings& s, rattle::TubeStatus* m) {
  m->mass_hat = mdl.mass_hat_kg;
  m->mass_sigma = mdl.mass_sigma_kg;
  m->mass_low = mdl.mass_low_kg;
  m->coverage_sigma = mdl.coverage_sigma;
  m->mrpi_epsilon = s.mrpi_epsilon;
  for (int a = 0; a < 3; ++a) {
    const tube_mpc::AxisTube& t = mdl.axis[a];
    m->k_position[a] = t.lqr.K(0);
    m->k_velocity[a] = t.lqr.K(1);
    m->force_max[a] = t.force_max_N;
    m->input_tightening[a] = t.tightening_N;
    m->tightened_force_max[a] = t.tightened_force_max_N;
    m->w_position[a] = t.w_half(0);
    m->w_velocity[a] = t.w_half(1);
    m->z_position[a] = t.mrpi.extent(0);
    m->z_velocity[a] = t.mrpi.extent(1);
    m->mrpi_terms[a] = t.mrpi.s;
    m->mrpi_alpha[a] = t.mrpi.alpha;
    m->z_polygon[a].position.clear();
    m->z_polygon[a].velocity.clear();
    for (const auto& v : simplifyConvexPolygon(t.polygon.vertices, 1e-3)) {
      m->z_polygon[a].position.push_back(v(0));
      m->z_polygon[a].velocity.push_back(v(1));
    }
  }
}

void fillStep(const tube_mpc::StepResult& r, rattle::TubeStatus* m) {
  m->nominal_position = msgs::toPointMsg(r.z0_world.head<3>());
  m->nominal_velocity = msgs::toMsg(Vec3(r.z0_world.tail<3>()));
  m->v = msgs::toMsg(r.v_world);
  m->u_anc = msgs::toMsg(r.u_anc_world);
  m->force = msgs::toMsg(r.force_world);
  m->error_position = msgs::toMsg(Vec3(r.error_world.head<3>()));
  m->error_velocity = msgs::toMsg(Vec3(r.error_world.tail<3>()));
  m->qp_iterations = static_cast<uint32_t>(r.qp_iterations);
}

rattle::Trajectory nominalToMsg(const tube_mpc::StepResult& r, double dt, const ros::Time& stamp,
                                const std::string& frame, uint32_t id) {
  model::Trajectory nominal;  // translational: no attitude; the first step's nominal force
  for (int k = 0; k <= r.horizon; ++k) {
    model::TrajectoryPoint p;
    p.t_s = stamp.toSec() + k * dt;
    p.r_world = r.nominal_world.col(k).head<3>();
    p.v_world = r.nominal_world.col(k).tail<3>();
    if (k == 0) p.force_world = r.v_world;
    nominal.add(p);
  }
  return msgs::toMsg(nominal, stamp.toSec(), frame, "tube_nominal", id, false);
}

visualization_msgs::MarkerArray tubeMarkers(const tube_mpc::StepResult& r, const tube_mpc::TubeModel& mdl,
                                            const ros::Time& stamp, const std::string& frame) {
  visualization_msgs::MarkerArray arr;
  visualization_msgs::Marker line;
  line.header.stamp = stamp;
  line.header.frame_id = frame;
  line.ns = "tube_mpc/nominal";
  line.id = 0;
  line.type = visualization_msgs::Marker::LINE_STRIP;
  line.action = visualization_msgs::Marker::ADD;
  line.pose.orientation.w = 1.0;
  line.scale.x = 0.005;
  line.color.r = 0.1;
  line.color.g = 0.8;
  line.color.b = 0.2;
  line.color.a = 1.0;
  for (int k = 0; k <= r.horizon; ++k) line.points.push_back(msgs::toPointMsg(r.nominal_world.col(k).head<3>()));
  arr.markers.push_back(line);

  visualization_msgs::Marker box = line;
  box.ns = "tube_mpc/tube";
  box.type = visualization_msgs::Marker::CUBE;
  box.points.clear();
  box.pose.position = msgs::toPointMsg(r.z0_world.head<3>());
  box.scale.x = 2.0 * mdl.axis[0].mrpi.extent(0);
  box.scale.y = 2.0 * mdl.axis[1].mrpi.extent(0);
  box.scale.z = 2.0 * mdl.axis[2].mrpi.extent(0);
  box.color.r = 1.0;
  box.color.g = 0.6;
  box.color.b = 0.0;
  box.color.a = 0.5;
  arr.markers.push_back(box);

  visualization_msgs::Marker arrow = line;
  arrow.ns = "tube_mpc/force";
  arrow.type = visualization_msgs::Marker::ARROW;
  arrow.points.clear();
  arrow.points.push_back(msgs::toPointMsg(r.z0_world.head<3>()));
  arrow.points.push_back(msgs::toPointMsg(Vec3(r.z0_world.head<3>() + 2.0 * r.force_world)));  // 2 m per N
  arrow.scale.x = 0.01;
  arrow.scale.y = 0.02;
  arrow.scale.z = 0.0;
  arrow.color.r = 0.9;
  arrow.color.g = 0.1;
  arrow.color.b = 0.1;
  arr.markers.push_back(arrow);
  return arr;
}

}  // namespace tube_mpc_node
}  // namespace rattle
