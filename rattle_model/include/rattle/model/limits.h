#pragma once
/// \file
/// One robot description for every force and torque limit: each layer derives the limit it may
/// plan with from the robot's planning limits (config/astrobee.yaml `limits.planning_force_max`,
/// `planning_torque_max`) and from what the layer below can execute, so that whatever a layer plans
/// the layer below executes without clipping. The chain (docs/limits.md has the numbers):
///
///   robot body box f_body (per body axis)
///     -> tube MPC world box F_w = inscribedWorldForceBox(f_body): |F_w| <= min f_body, so a world
///        command inside it never exceeds a body axis at any attitude;
///     -> tube nominal input box F_w - h_Z(K) (the tube's tightening for the current mass
///        uncertainty; published in rattle/TubeStatus.tightened_force_max): the tube guarantees
///        v + K e inside F_w for every nominal v inside it;
///     -> local plan: R(q_k) F_k inside the tightened box (rattle_local_planner, PlanRequest::
///        force_max_world), F_k also inside the body box;
///     -> global plan primitives: primitiveForceMagnitude(tightened box at planning time, mass
///        estimate, fraction): the force the tube needs to follow a primitive flown by the true mass
///        is inside the tightened box, with a fraction left for the local plan's excitation.
///
/// Pure functions; throw std::invalid_argument on non-positive or non-finite limits.
#include <string>

#include "rattle/model/types.h"

namespace rattle {
namespace model {

/// Per-world-axis force box inscribed in the body box at every attitude: min_i(f_body_i) / sqrt(3)
/// on each world axis (a world vector in it has norm <= min_i f_body_i, so every body component
/// is within its limit whatever the rotation). N.
Vec3 inscribedWorldForceBox(const Vec3& force_max_body_N);

/// Largest |F| of a world force inside the per-axis box at every direction: min_i(box_i). N.
double forceBallRadius(const Vec3& force_max_world_N);

/// Magnitude (N) of the global planner's axis primitives (+-F on one world axis) such that the
/// tube can execute a primitive planned with the mass estimate m_hat when the true mass is anywhere
/// in [m_hat - k sigma, m_hat + k sigma] (the tube's disturbance set): the force needed for the
/// planned acceleration F / m_hat is at most F (m_hat + k sigma) / m_hat, so
///   F = fraction * min_i(executable_i) * m_hat / (m_hat + k sigma).
/// `executable_force_max_world_N`: the tube's tightened world limit at planning time;
/// `fraction` in (0, 1]: the share of it a primitive may use (the rest is left to the local plan's
/// information-seeking excitation and to tracking).
double primitiveForceMagnitude(const Vec3& executable_force_max_world_N, double mass_hat_kg, double mass_sigma_kg,
                               double sigma_multiplier, double fraction);

/// What the tube MPC reports to the planners above it (rattle/TubeStatus on the graph, the tube
/// MPC's model in the in-process runner): what it can execute at the current estimate and how far
/// the robot may be from its nominal.
struct TubeReport {
  bool certified{false};                       ///< a certified tube is in use (full or reduced coverage)
  Vec3 executable_force_world_N{Vec3::Zero()};  ///< nominal input box F_max - h_Z(K) per world axis
  Vec3 z_extent_world_m{Vec3::Zero()};          ///< position extents of Z per world axis
  double mass_hat_kg{0.0};
  double mass_sigma_kg{0.0};
  double coverage_sigma{0.0};                   ///< multiplier k' of sigma that W covers
  /// Why the report cannot be used ("" when it can): not certified, or a value out of range.
  std::string problem() const;
};

/// The global planner's primitive magnitude for a usable report (primitiveForceMagnitude of its
/// executable box and mass estimate).
double primitiveForce(const TubeReport& report, double fraction);

/// True when the world force f_world, held at attitude q_world_body, is inside the per-world-axis
/// box and its body components inside the body box (with tolerance tol_N on each).
bool forceWithinLimits(const Vec3& f_world_N, const Eigen::Quaterniond& q_world_body, const Vec3& force_max_world_N,
                       const Vec3& force_max_body_N, double tol_N = 0.0);

}  // namespace model
}  // namespace rattle
