#include "rattle/msgs/conversions.h"

#include <cmath>

namespace rattle {
namespace msgs {

geometry_msgs::Vector3 toMsg(const Vec3& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}
Vec3 fromMsg(const geometry_msgs::Vector3& m) { return Vec3(m.x, m.y, m.z); }
geometry_msgs::Point toPointMsg(const Vec3& v) {
  geometry_msgs::Point m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}
Vec3 fromMsg(const geometry_msgs::Point& m) { return Vec3(m.x, m.y, m.z); }
geometry_msgs::Quaternion toMsg(const Eigen::Quaterniond& q) {
  geometry_msgs::Quaternion m;
  m.x = q.x();
  m.y = q.y();
  m.z = q.z();
  m.w = q.w();
  return m;
}
Eigen::Quaterniond fromMsg(const geometry_msgs::Quaternion& m) { return Eigen::Quaterniond(m.w, m.x, m.y, m.z); }

rattle::EllipsoidObstacle toMsg(const model::Ellipsoid& e) {
  rattle::EllipsoidObstacle m;
  m.id = e.id;
  m.center = toPointMsg(e.center_world);
  m.semi_axes = toMsg(e.semi_axes);
  m.orientation = toMsg(e.world_R_ellipsoid);
  return m;
}
model::Ellipsoid fromMsg(const rattle::EllipsoidObstacle& m) {
  model::Ellipsoid e;
  e.id = m.id;
  e.center_world = fromMsg(m.center);
  e.semi_axes = fromMsg(m.semi_axes);
  e.world_R_ellipsoid = fromMsg(m.orientation);
  // An all-zero quaternion (default-constructed message) means axis-aligned.
  if (e.world_R_ellipsoid.coeffs().isZero(0.0)) e.world_R_ellipsoid = Eigen::Quaterniond::Identity();
  return e;
}
std::vector<model::Ellipsoid> fromMsg(const rattle::EllipsoidObstacleArray& m) {
  std::vector<model::Ellipsoid> v;
  for (const auto& o : m.obstacles) v.push_back(fromMsg(o));
  return v;
}

nav_msgs::Odometry toOdometry(const State& x, const ros::Time& stamp, const std::string& world_frame,
                              const std::string& body_frame) {
  nav_msgs::Odometry m;
  m.header.stamp = stamp;
  m.header.frame_id = world_frame;
  m.child_frame_id = body_frame;
  m.pose.pose.position = toPointMsg(x.segment<3>(model::kPos));
  m.pose.pose.orientation = toMsg(model::quatFromState(x));
  m.twist.twist.linear = toMsg(Vec3(x.segment<3>(model::kVel)));
  m.twist.twist.angular = toMsg(Vec3(x.segment<3>(model::kOmega)));
  return m;
}
State fromOdometry(const nav_msgs::Odometry& m) {
  return model::makeState(fromMsg(m.pose.pose.position), fromMsg(m.twist.twist.linear),
                          fromMsg(m.pose.pose.orientation), fromMsg(m.twist.twist.angular));
}

rattle::ParameterEstimate toMsg(const model::Theta& theta, const model::Mat4& cov, const ros::Time& stamp) {
  rattle::ParameterEstimate m;
  m.header.stamp = stamp;
  m.mass = theta(0);
  for (int i = 0; i < 3; ++i) m.inertia[i] = theta(1 + i);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.covariance[4 * r + c] = cov(r, c);
  return m;
}
void fromMsg(const rattle::ParameterEstimate& m, model::Theta* theta, model::Mat4* cov) {
  if (theta != nullptr) *theta << m.mass, m.inertia[0], m.inertia[1], m.inertia[2];
  if (cov != nullptr)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) (*cov)(r, c) = m.covariance[4 * r + c];
}

geometry_msgs::WrenchStamped toWrenchMsg(const model::Input& u, const ros::Time& stamp, const std::string& frame) {
  geometry_msgs::WrenchStamped m;
  m.header.stamp = stamp;
  m.header.frame_id = frame;
  m.wrench.force = toMsg(Vec3(u.head<3>()));
  m.wrench.torque = toMsg(Vec3(u.tail<3>()));
  return m;
}
model::Input fromMsg(const geometry_msgs::WrenchStamped& m) {
  model::Input u;
  u << fromMsg(m.wrench.force), fromMsg(m.wrench.torque);
  return u;
}

namespace {
bool fin(const geometry_msgs::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool fin(const geometry_msgs::Point& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool fin(const geometry_msgs::Quaternion& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}
}  // namespace

bool allFinite(const nav_msgs::Odometry& m) {
  return fin(m.pose.pose.position) && fin(m.pose.pose.orientation) && fin(m.twist.twist.linear) &&
         fin(m.twist.twist.angular);
}
bool allFinite(const geometry_msgs::WrenchStamped& m) { return fin(m.wrench.force) && fin(m.wrench.torque); }
bool allFinite(const rattle::ParameterEstimate& m) {
  if (!std::isfinite(m.mass)) return false;
  for (double v : m.inertia)
    if (!std::isfinite(v)) return false;
  for (double v : m.covariance)
    if (!std::isfinite(v)) return false;
  return true;
}

model::TubeReport fromMsg(const rattle::TubeStatus& m) {
  model::TubeReport r;
  r.certified = m.status == rattle::TubeStatus::OK || m.status == rattle::TubeStatus::REDUCED_COVERAGE ||
                m.status == rattle::TubeStatus::QP_NOT_OPTIMAL;
  for (int a = 0; a < 3; ++a) {
    r.executable_force_world_N(a) = m.tightened_force_max[a];
    r.z_extent_world_m(a) = m.z_position[a];
  }
  r.mass_hat_kg = m.mass_hat;
  r.mass_sigma_kg = m.mass_sigma;
  r.coverage_sigma = m.coverage_sigma;
  return r;
}

}  // namespace msgs
}  // namespace rattle
