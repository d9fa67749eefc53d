#pragma once
/// \file
/// The only reader and writer of rattle/Trajectory: every node converts the flight loop's one
/// trajectory type (rattle/model/trajectory.h) through these two functions.
///
/// Conventions of the message, written here once:
/// - row times are header.stamp + time_from_start (absolute seconds on the ROS clock);
/// - "no attitude": a row of a translational plan carries the all-zero orientation quaternion;
///   a reader gives such rows the attitude the robot should hold (`attitude_if_none`);
/// - any other orientation must be a unit quaternion within model::kUnitQuaternionTolerance
///   (normalised on reading);
/// - force_world and torque_body are held from a row to the next; force_body is the same force in
///   body axes (R(q)^T force_world; zero on rows without attitude);
/// - a row at the time of the previous row (a join of two segments) is dropped on reading, a row
///   before it makes the message invalid.
#include <cstdint>
#include <string>

#include <rattle/Trajectory.h>

#include "rattle/model/trajectory.h"

namespace rattle {
namespace msgs {

/// model::Trajectory -> rattle/Trajectory, stamped at `stamp_s` (rows at t_s - stamp_s). With
/// `with_attitude` false the rows carry no attitude (a translational plan).
rattle::Trajectory toMsg(const model::Trajectory& trajectory, double stamp_s, const std::string& frame_id,
                         const std::string& source, uint32_t plan_id, bool with_attitude = true);

/// rattle/Trajectory -> model::Trajectory by the conventions above. Returns false with `why` for
/// an empty message, a non-finite value, a quaternion neither zero nor unit, or times that go
/// back. `has_attitude` (optional) is set false when any row carries no attitude.
bool fromMsg(const rattle::Trajectory& m, const Eigen::Quaterniond& attitude_if_none, model::Trajectory* trajectory,
             std::string* why, bool* has_attitude = nullptr);

/// s; a plan whose first row lies further than this ahead of now is refused by the nodes that fly it.
constexpr double kPlanFutureS = 10.0;

/// A plan to fly from now (the local planner's and the tube MPC's input): not empty, in
/// `world_frame` (or no frame), rows that fromMsg reads, not over before `t_now_s` and not
/// starting more than kPlanFutureS after it. Returns "" with *trajectory (and *has_attitude)
/// filled, else why the plan is refused.
std::string readCurrentPlan(const rattle::Trajectory& m, const std::string& world_frame, double t_now_s,
                            const Eigen::Quaterniond& attitude_if_none, model::Trajectory* trajectory,
                            bool* has_attitude = nullptr);

}  // namespace msgs
}  // namespace rattle
