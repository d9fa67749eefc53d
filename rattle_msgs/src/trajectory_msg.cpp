#include "rattle/msgs/trajectory_msg.h"

#include <cmath>

#include "rattle/msgs/conversions.h"

namespace rattle {
namespace msgs {

rattle::Trajectory toMsg(const model::Trajectory& trajectory, double stamp_s, const std::string& frame_id,
                         const std::string& source, uint32_t plan_id, bool with_attitude) {
  rattle::Trajectory m;
  m.header.stamp = ros::Time(stamp_s);
  m.header.frame_id = frame_id;
  m.source = source;
  m.plan_id = plan_id;
  m.stop_duration = trajectory.stop_duration_s;
  m.points.reserve(trajectory.size());
  for (const model::TrajectoryPoint& p : trajectory.points) {
    rattle::TrajectoryPoint row;
    row.time_from_start = ros::Duration(p.t_s - stamp_s);
    row.position = toPointMsg(p.r_world);
    row.velocity = toMsg(p.v_world);
    if (with_attitude) {
      row.orientation = toMsg(p.q_world_body);
      row.force_body = toMsg(Vec3(p.q_world_body.conjugate() * p.force_world));
    } else {
      row.orientation.w = 0.0;  // geometry_msgs default: all zero = no attitude
    }
    row.angular_velocity = toMsg(p.omega_body);
    row.force_world = toMsg(p.force_world);
    row.torque_body = toMsg(p.torque_body);
    m.points.push_back(row);
  }
  return m;
}

bool fromMsg(const rattle::Trajectory& m, const Eigen::Quaterniond& attitude_if_none, model::Trajectory* trajectory,
             std::string* why, bool* has_attitude) {
  auto fail = [why](const std::string& w) {
    if (why != nullptr) *why = w;
    return false;
  };
  trajectory->points.clear();
  trajectory->points.reserve(m.points.size());
  if (has_attitude != nullptr) *has_attitude = true;
  if (m.points.empty()) return fail("empty trajectory");
  if (!std::isfinite(m.stop_duration) || m.stop_duration < 0.0) {
    return fail("stop_duration " + std::to_string(m.stop_duration) + " s is not finite and >= 0");
  }
  trajectory->stop_duration_s = m.stop_duration;
  for (size_t i = 0; i < m.points.size(); ++i) {
    const rattle::TrajectoryPoint& row = m.points[i];
    model::TrajectoryPoint p;
    p.t_s = (m.header.stamp + row.time_from_start).toSec();
    p.r_world = fromMsg(row.position);
    p.v_world = fromMsg(row.velocity);
    const Eigen::Quaterniond q = fromMsg(row.orientation);
    if (q.coeffs().isZero(0.0)) {
      p.q_world_body = attitude_if_none;
      if (has_attitude != nullptr) *has_attitude = false;
    } else if (model::isUnitQuaternion(q)) {
      p.q_world_body = q.normalized();
    } else {
      return fail("row " + std::to_string(i) + ": orientation is neither zero (no attitude) nor a unit quaternion");
    }
    p.omega_body = fromMsg(row.angular_velocity);
    p.force_world = fromMsg(row.force_world);
    p.torque_body = fromMsg(row.torque_body);
    if (!trajectory->empty() && p.t_s == trajectory->endTime()) continue;  // a segment join: keep the first
    if (!trajectory->add(p)) return fail("row " + std::to_string(i) + ": time goes back or a value is not finite");
  }
  return trajectory->valid(why);
}

std::string readCurrentPlan(const rattle::Trajectory& m, const std::string& world_frame, double t_now_s,
                            const Eigen::Quaterniond& attitude_if_none, model::Trajectory* trajectory,
                            bool* has_attitude) {
  if (m.points.empty()) return "empty plan";
  if (!m.header.frame_id.empty() && m.header.frame_id != world_frame) {
    return "frame '" + m.header.frame_id + "', expected '" + world_frame + "'";
  }
  std::string why;
  if (!fromMsg(m, attitude_if_none, trajectory, &why, has_attitude)) return why;
  if (trajectory->endTime() < t_now_s) {
    return "plan ended before now (" + std::to_string(t_now_s - trajectory->endTime()) + " s ago)";
  }
  if (trajectory->startTime() > t_now_s + kPlanFutureS) {
    return "plan starts too far in the future (" + std::to_string(trajectory->startTime() - t_now_s) + " s)";
  }
  return "";
}

}  // namespace msgs
}  // namespace rattle
