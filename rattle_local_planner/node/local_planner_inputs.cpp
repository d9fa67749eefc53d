#include "local_planner_inputs.h"

#include <Eigen/Cholesky>
#include <algorithm>

#include "rattle/mission/glue.h"
#include "rattle/msgs/conversions.h"
#include "rattle/msgs/trajectory_msg.h"

namespace rattle {
namespace local_planner_node {

namespace {

std::string wrongFrame(const std::string& got, const std::string& expected) {
  return "frame '" + got + "', expected '" + expected + "'";
}

}  // namespace

std::string checkOdometry(const nav_msgs::Odometry& m, const std::string& frame_id) {
  if (!msgs::allFinite(m)) return "non-finite value";
  if (m.header.frame_id != frame_id) return wrongFrame(m.header.frame_id, frame_id);
  if (!model::isUnitQuaternion(msgs::fromMsg(m.pose.pose.orientation))) return "orientation is not a unit quaternion";
  return "";
}

std::string checkEstimate(const rattle::ParameterEstimate& m, model::Theta* theta, model::Mat4* P) {
  if (!msgs::allFinite(m)) return "non-finite value (NaN estimate)";
  model::Theta th;
  model::Mat4 cov;
  msgs::fromMsg(m, &th, &cov);
  if ((th.array() <= 0.0).any()) return "non-positive mass or inertia";
  if ((cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, cov.cwiseAbs().maxCoeff())) {
    return "covariance is not symmetric";
  }
  if (Eigen::LLT<model::Mat4>(cov).info() != Eigen::Success) return "covariance is not positive definite";
  *theta = th;
  *P = cov;
  return "";
}

std::string checkObstacles(const rattle::EllipsoidObstacleArray& m, const std::string& frame_id,
                           std::vector<model::Ellipsoid>* obstacles) {
  if (!m.header.frame_id.empty() && m.header.frame_id != frame_id) return wrongFrame(m.header.frame_id, frame_id);
  std::vector<model::Ellipsoid> obs = msgs::fromMsg(m);
  for (const auto& e : obs) {
    if (!e.valid()) return "obstacle '" + e.id + "': " + e.invalidReason();
  }
  *obstacles = std::move(obs);
  return "";
}

std::string checkGlobalPlan(const rattle::Trajectory& m, const std::string& frame_id, double t_now_s, GlobalPlan* plan) {
  GlobalPlan g;
  const std::string why =
      msgs::readCurrentPlan(m, frame_id, t_now_s, Eigen::Quaterniond::Identity(), &g.trajectory, &g.has_attitude);
  if (!why.empty()) return why;
  g.ref = mission::toReference(g.trajectory);
  g.msg = m;
  *plan = std::move(g);
  return "";
}

local_planner::ReferenceTrajectory solveReference(const GlobalPlan& plan, const model::State& x0) {
  if (plan.has_attitude) return plan.ref;
  local_planner::ReferenceTrajectory ref;
  for (size_t i = 0; i < plan.ref.size(); ++i) {
    model::State x = plan.ref.states()[i];
    x.segment<4>(model::kQuat) = x0.segment<4>(model::kQuat);
    ref.add(plan.ref.times()[i], x);
  }
  return ref;
}

local_planner::PlanRequest planRequest(const Snapshot& s, const local_planner::ReferenceTrajectory* reference) {
  local_planner::PlanRequest req;
  req.t0_s = s.stamp.toSec();
  req.x0 = s.x0;
  req.theta_hat = s.theta;
  req.covariance = s.covariance;
  req.reference = reference;
  req.world = mission::robustWorld(s.world, s.tube_extent_world);
  req.motion_tracked_s = s.motion_tracked_s;
  req.force_max_world = s.force_max_world;
  return req;
}

}  // namespace local_planner_node
}  // namespace rattle
