#pragma once
/// \file
/// Symmetric toMsg / fromMsg conversions between rattle_model types and ROS messages.
/// Quaternions: the model stores w-first, messages x, y, z, w; these functions are the only
/// place where the order changes.
#include <string>
#include <vector>

#include <geometry_msgs/Point.h>
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Quaternion.h>
#include <geometry_msgs/Vector3.h>
#include <geometry_msgs/WrenchStamped.h>
#include <nav_msgs/Odometry.h>
#include <rattle/EllipsoidObstacle.h>
#include <rattle/EllipsoidObstacleArray.h>
#include <rattle/ParameterEstimate.h>
#include <rattle/Trajectory.h>
#include <rattle/TubeStatus.h>

#include "rattle/model/limits.h"
#include "rattle/model/types.h"
#include "rattle/model/world.h"

namespace rattle {
namespace msgs {

using model::State;
using model::Vec3;

geometry_msgs::Vector3 toMsg(const Vec3& v);
Vec3 fromMsg(const geometry_msgs::Vector3& m);
geometry_msgs::Point toPointMsg(const Vec3& v);
Vec3 fromMsg(const geometry_msgs::Point& m);
geometry_msgs::Quaternion toMsg(const Eigen::Quaterniond& q);
Eigen::Quaterniond fromMsg(const geometry_msgs::Quaternion& m);

rattle::EllipsoidObstacle toMsg(const model::Ellipsoid& e);
model::Ellipsoid fromMsg(const rattle::EllipsoidObstacle& m);
std::vector<model::Ellipsoid> fromMsg(const rattle::EllipsoidObstacleArray& m);

/// Odometry: pose = r_world, q_world_body; twist.linear = v_world (child frame convention of this
/// project: linear velocity in world axes), twist.angular = omega_body. See README.
nav_msgs::Odometry toOdometry(const State& x, const ros::Time& stamp, const std::string& world_frame,
                              const std::string& body_frame);
State fromOdometry(const nav_msgs::Odometry& m);

/// Parameter estimate <-> theta and 4x4 covariance.
rattle::ParameterEstimate toMsg(const model::Theta& theta, const model::Mat4& cov, const ros::Time& stamp);
void fromMsg(const rattle::ParameterEstimate& m, model::Theta* theta, model::Mat4* cov);

/// Wrench [F_body, tau_body].
geometry_msgs::WrenchStamped toWrenchMsg(const model::Input& u, const ros::Time& stamp, const std::string& frame);
model::Input fromMsg(const geometry_msgs::WrenchStamped& m);

/// The tube's report to the planners (certified: status OK, REDUCED_COVERAGE or QP_NOT_OPTIMAL).
model::TubeReport fromMsg(const rattle::TubeStatus& m);

/// True when every number in the message is finite.
bool allFinite(const nav_msgs::Odometry& m);
bool allFinite(const geometry_msgs::WrenchStamped& m);
bool allFinite(const rattle::ParameterEstimate& m);

}  // namespace msgs
}  // namespace rattle
