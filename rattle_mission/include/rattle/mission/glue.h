#pragma once
/// \file
/// The flight loop's glue, written once: the ROS nodes and the in-process runner (runner.h) both
/// call these, so the code that is tested end to end is the code that flies.
/// - conversions of the planners' outputs to the one trajectory type (model::Trajectory);
/// - the fallback segment flown when a local plan fails;
/// - the choice of the controller's reference (local plan, global plan or hold);
/// - the composition of the body wrench (world force into body axes and clipped, attitude control
///   with the plan's torque as feed-forward, torque cap);
/// - the world the local planner plans in, made robust by the tube's current Z.
#include <string>

#include "rattle/global_planner/plan.h"
#include "rattle/local_planner/local_planner.h"
#include "rattle/model/limits.h"
#include "rattle/model/trajectory.h"
#include "rattle/model/world.h"
#include "rattle/tube_mpc/attitude_control.h"
#include "rattle/tube_mpc/tube_mpc.h"

namespace rattle {
namespace mission {

using model::Vec3;

/// A solved local plan as a trajectory: rows at t0 + k dt with the plan's states; row k holds the
/// plan's input u_k (its body force rotated into the world frame at the row's attitude, its torque);
/// the last row holds the plan's stop force, over its stop_duration_s (LocalPlan::stop_duration_s).
model::Trajectory fromLocalPlan(const local_planner::LocalPlan& plan);

/// A global plan (translational, world forces) that starts at t_start_s, flown at a fixed attitude.
model::Trajectory fromGlobalPlan(const global_planner::Plan& plan, double t_start_s,
                                 const Eigen::Quaterniond& q_world_body);

/// The global plan as the local planner's reference (positions, velocities, the plan's attitude).
local_planner::ReferenceTrajectory toReference(const model::Trajectory& global);

/// What is flown when a local plan fails: the global plan's segment from its point nearest to the
/// robot (searched on a 0.1 s grid), retimed to start at t_now_s and sampled every dt_s for N steps.
/// Local plans leave the global plan on purpose (excitation), so the global plan's point at t_now
/// can be far from the robot, and steering straight to it may cut across an obstacle.
model::Trajectory fallbackSegment(const model::Trajectory& global, const Vec3& r_world, double t_now_s, int N,
                                  double dt_s);

/// The controller's reference and where it comes from.
/// kLocalStopping: past the local plan's end, on its stop (model::Trajectory::stop_duration_s).
enum class ReferenceMode { kHold, kLocal, kLocalStopping, kLocalEnded, kGlobal, kGlobalEnded };
const char* toString(ReferenceMode m);

struct ReferenceChoice {
  ReferenceMode mode{ReferenceMode::kHold};
  const model::Trajectory* plan{nullptr};  ///< null when holding
  model::TrajectoryPoint hold;             ///< the pose held when plan is null
};

/// Chooses the reference: the local plan (also after its end, while it is the newest plan and a
/// global plan is absent or older), else the global plan, else a hold at the first state seen.
class ReferenceSelector {
 public:
  /// The pose to hold before any plan (set once, from the first state).
  void setHold(const Vec3& r_world, const Eigen::Quaterniond& q_world_body);
  bool hasHold() const { return have_hold_; }
  void setLocalPlan(model::Trajectory plan);
  void setGlobalPlan(model::Trajectory plan);
  bool hasLocal() const { return have_local_; }
  bool hasGlobal() const { return have_global_; }
  const model::Trajectory& localPlan() const { return local_; }
  const model::Trajectory& globalPlan() const { return global_; }
  ReferenceChoice select(double t_s) const;

 private:
  model::Trajectory local_, global_;
  bool have_local_{false}, have_global_{false}, last_is_local_{false}, have_hold_{false};
  model::TrajectoryPoint hold_;
};

/// The robot's limits the wrench is clipped to (robot file: planning_force_max / planning_torque_max).
struct WrenchLimits {
  Vec3 force_max_body{Vec3::Zero()};   ///< N per body axis
  Vec3 torque_max_body{Vec3::Zero()};  ///< N m per body axis
};

struct ComposedWrench {
  model::Input u_body{model::Input::Zero()};  ///< [F_body, tau_body] sent to the robot
  Vec3 tau_feedforward_body{Vec3::Zero()};  ///< the reference's (planned) torque
  Vec3 tau_feedback_body{Vec3::Zero()};     ///< what the attitude control adds to it (after the caps)
  bool force_clipped{false};   ///< a body axis of the force exceeded its limit
  bool torque_clipped{false};  ///< the torque norm cap or a body-axis limit was active
};

/// Body wrench from the controller's world force and the attitude reference: F_body = R^T F_world
/// clipped per body axis; tau = tube_mpc::attitudeControl (the reference's torque as feed-forward,
/// feedback on the attitude and rate errors scaled by the current inertia estimate), capped in
/// norm and clipped per body axis.
ComposedWrench composeWrench(const Vec3& force_world, const Eigen::Quaterniond& q_world_body, const Vec3& omega_body,
                             const model::TrajectoryPoint& attitude_ref, const tube_mpc::AttitudeControlGains& gains,
                             const Vec3& inertia_diag_hat, const WrenchLimits& limits);

/// The tube MPC's report to the planners (what rattle/TubeStatus carries on the graph).
model::TubeReport tubeReport(const tube_mpc::TubeMpc& mpc);

/// The world the local planner plans in, robust to the tube: the robot's centre stays within the
/// tube's position extents z_extent_world (per world axis, m) of the nominal, so every obstacle is
/// kept |z_extent| further away (the radius of the sphere around the Z box) and the bounds are
/// moved in by z_extent per axis (never past the bounds' centre).
model::World robustWorld(const model::World& world, const Vec3& z_extent_world);

}  // namespace mission
}  // namespace rattle
