#pragma once
/// \file
/// The one trajectory type of the flight loop: what the global planner plans, what the local
/// planner plans and tracks, and what the tube MPC and the attitude controller fly, with one
/// interpolation rule for all of them:
/// - position by the cubic Hermite spline through (r, v) of neighbouring rows, velocity by its
///   derivative (exact for the constant-force segments of the global planner's primitives);
/// - attitude by slerp, angular velocity linearly;
/// - inputs (force_world, torque_body) held from a row to the next (zero-order hold, as both
///   planners define them);
/// - before the first row: the first row;
/// - after the last row: its stop, when stop_duration_s > 0: a straight-line stop from the last
///   row's velocity at constant deceleration (v_N / stop_duration_s), the last row's force_world
///   (the force that decelerates it) held over it, then at rest where it ends; else the last pose
///   at rest at once. Zero torque, the last attitude at rest throughout.
/// Times are absolute seconds on the caller's clock.
#include <string>
#include <vector>

#include "rattle/model/types.h"

namespace rattle {
namespace model {

struct TrajectoryPoint {
  double t_s{0.0};  ///< absolute time (s)
  Vec3 r_world{Vec3::Zero()};
  Vec3 v_world{Vec3::Zero()};
  Eigen::Quaterniond q_world_body{Eigen::Quaterniond::Identity()};
  Vec3 omega_body{Vec3::Zero()};
  Vec3 force_world{Vec3::Zero()};  ///< N, held from this row to the next
  Vec3 torque_body{Vec3::Zero()};  ///< N m, held from this row to the next
};

struct Trajectory {
  std::vector<TrajectoryPoint> points;  ///< strictly increasing t_s
  /// Duration (s) of the stop after the last row (see the file comment); 0: none. A local plan
  /// ends where this stop, at its terminal braking deceleration, keeps clear of the obstacles, so
  /// a controller that looks past the plan's end follows that stop rather than cutting towards a
  /// hold at the last position.
  double stop_duration_s{0.0};

  bool empty() const { return points.empty(); }
  size_t size() const { return points.size(); }
  double startTime() const { return points.front().t_s; }
  double endTime() const { return points.back().t_s; }
  /// When the trajectory is at rest for good: endTime() + stop_duration_s.
  double restTime() const { return points.back().t_s + stop_duration_s; }
  /// True when non-empty, finite, with strictly increasing times and unit quaternions (1e-6), and a
  /// finite stop_duration_s >= 0.
  bool valid(std::string* why = nullptr) const;
  /// Appends a row; false (nothing added) when t is not after the last row or a value is not finite.
  /// The quaternion is normalised and its sign chosen nearest to the previous row's.
  bool add(const TrajectoryPoint& p);
};

/// The trajectory at t_s by the rule above (requires !empty()).
TrajectoryPoint sampleTrajectory(const Trajectory& trajectory, double t_s);

/// Index of the row whose input acts at t_s (the last row with t <= t_s), or -1 before the first row.
int activeRow(const Trajectory& trajectory, double t_s);

}  // namespace model
}  // namespace rattle
