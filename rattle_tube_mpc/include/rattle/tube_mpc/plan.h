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

}  // namespace tube_mpc
}  // namespace rattle
