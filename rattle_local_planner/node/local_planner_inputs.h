#pragma once
// The local planner node's inputs: each message checked and converted (odometry, estimate,
// obstacles, global plan), and the request of one solve built from the newest of them. ROS
// message types, no ROS graph.
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nav_msgs/Odometry.h>
#include <rattle/EllipsoidObstacleArray.h>
#include <rattle/ParameterEstimate.h>
#include <rattle/Trajectory.h>
#include <ros/time.h>

#include "rattle/local_planner/local_planner.h"
#include "rattle/model/trajectory.h"
#include "rattle/model/world.h"

namespace rattle {
namespace local_planner_node {

/// A validated global plan, immutable once stored (shared between the callbacks and the worker).
struct GlobalPlan {
  local_planner::ReferenceTrajectory ref;
  model::Trajectory trajectory;  ///< with the plan's inputs, for the fallback segment
  bool has_attitude{true};
  rattle::Trajectory msg;
};

// Each check returns "" when the message may be used, else why it is refused (the node counts it
// and keeps what it had).

/// Finite, in `frame_id`, with a unit orientation (its age is the node's to judge).
std::string checkOdometry(const nav_msgs::Odometry& m, const std::string& frame_id);
/// Finite, positive parameters, a symmetric positive-definite covariance: then *theta and *P.
std::string checkEstimate(const rattle::ParameterEstimate& m, model::Theta* theta, model::Mat4* P);
/// In `frame_id` (or no frame), every ellipsoid valid: then *obstacles.
std::string checkObstacles(const rattle::EllipsoidObstacleArray& m, const std::string& frame_id,
                           std::vector<model::Ellipsoid>* obstacles);
/// A current plan by msgs::readCurrentPlan (not empty, in `frame_id` or no frame, rows that parse,
/// not over at `t_now_s`, not starting more than msgs::kPlanFutureS later): then *plan with its
/// reference.
std::string checkGlobalPlan(const rattle::Trajectory& m, const std::string& frame_id, double t_now_s, GlobalPlan* plan);

/// The inputs of one solve, copied under the node's lock when the worker starts it.
struct Snapshot {
  std::string why;
  std::shared_ptr<const GlobalPlan> global;
  model::State x0{model::State::Zero()};  ///< the start state (mission::replanStart)
  bool from_plan{false};                  ///< x0 is the current plan's state at `stamp`, not the odometry
  ros::Time stamp;
  model::Theta theta{model::Theta::Zero()};
  model::Mat4 covariance{model::Mat4::Identity()};
  model::World world;
  model::Vec3 tube_extent_world{model::Vec3::Zero()};
  double motion_tracked_s{std::numeric_limits<double>::infinity()};
  std::optional<model::Vec3> force_max_world;  ///< the tube's executable limit, if its status is fresh
};

/// The reference of a solve: the global plan's; a plan without attitude (translational) holds the
/// robot's current attitude.
local_planner::ReferenceTrajectory solveReference(const GlobalPlan& plan, const model::State& x0);
/// The request of a solve from `s` on `reference` (kept by the caller): the tube's extents as
/// margin (the glue's robust world), its executable force limit when fresh.
local_planner::PlanRequest planRequest(const Snapshot& s, const local_planner::ReferenceTrajectory* reference);

}  // namespace local_planner_node
}  // namespace rattle
