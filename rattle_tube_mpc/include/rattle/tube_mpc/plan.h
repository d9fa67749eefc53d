#pragma once
/// \file
/// The plan the tube MPC tracks is the flight loop's one trajectory type (rattle/model/trajectory.h),
/// with its one interpolation rule; this header adds the resampling to the controller's step.
#include "rattle/model/trajectory.h"
#include "rattle/tube_mpc/tube_mpc.h"

namespace rattle {
namespace tube_mpc {

using PlanPoint = model::TrajectoryPoint;
using Plan = model::Trajectory;

/// Samples the plan at t_s (model::sampleTrajectory).
inline PlanPoint samplePlan(const Plan& plan, double t_s) { return model::sampleTrajectory(plan, t_s); }

/// Fills the MPC reference for times t0 + k dt, k = 0..N; the force of step k is the average of
/// the held force over [t_k, t_k + dt] (exact in impulse when a step straddles rows).
void fillReference(const Plan& plan, double t0_s, double dt_s, int horizon, Reference* ref);

/// A plan is made from the robot's state at its start time and reaches the controller a solve
/// time plus a link latency later; a robot that held still meanwhile (its previous plan ended, or
/// a plan was lost) is then far behind the plan's reference "now" and, with a plan at the force
/// limit, never catches up. The delay d in [0, min(t_now - start, max_delay_s)] (steps of step_s)
/// for which the plan's point at t_now - d best matches the robot's translational state x_now:
/// |r - r_plan|^2 + (velocity_weight_s |v - v_plan|)^2. 0 for a plan the robot is following.
double alignmentDelay(const Plan& plan, double t_now_s, const model::TransState& x_now, double max_delay_s,
                      double velocity_weight_s, double step_s);

/// The same plan d seconds later (every point's time + d).
void delayPlan(Plan* plan, double d_s);

}  // namespace tube_mpc
}  // namespace rattle
