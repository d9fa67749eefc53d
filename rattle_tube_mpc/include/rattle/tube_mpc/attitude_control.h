#pragma once
/// \file
/// Attitude tracking of a plan: the plan's torque as feedforward, and a critically damped
/// feedback, scaled by the current inertia estimate, that corrects the deviation from the planned
/// attitude and rate.
///
/// Notation: q = q_world_body (measured), q_r = planned q_world_body, omega (body axes, measured),
/// omega_r and tau_ff the planned rate and torque (axes of the planned body), J_hat = diag of the
/// current inertia estimate. With the error rotation q_e = q_r^{-1} (x) q (body -> planned body),
/// R_e = R(q_e) and the planned rate in body axes \f$ \bar\omega_r = R_e^T \omega_r \f$:
/// \f[ e = 2\,\mathrm{sgn}(q_{e,w})\,\mathrm{vec}(q_e), \qquad \omega_e = \omega - \bar\omega_r, \qquad
///     \alpha_r = \hat J^{-1}(\tau_{ff} - \omega_r \times \hat J \omega_r), \f]
/// \f[ \tau = \hat J\,\big(R_e^T \alpha_r - \omega \times \bar\omega_r
///            - \omega_n^2 e - 2\zeta\omega_n \omega_e\big) + \omega \times \hat J \omega. \f]
/// alpha_r is the plan's angular acceleration under the current model. On the plan (e = 0,
/// omega = omega_r) the law returns exactly tau_ff, the plan's torque: the gyroscopic torque of
/// the planned motion is in tau_ff already and is not added twice. Off the plan, the gyroscopic
/// torque omega x J omega of the actual motion replaces the planned one, and -omega x omega_r is the
/// transport term of the rotating reference. When J_hat is the true inertia, the rate error then
/// obeys exactly \f$ \dot\omega_e = -\omega_n^2 e - 2\zeta\omega_n\omega_e \f$ (the geometric
/// tracking law of Lee, Leok and McClamroch 2010, here with the quaternion error), and for small e
/// \f$ \dot e \approx \omega_e \f$: a linear second-order error with natural frequency wn and
/// damping zeta whatever the robot's inertia, because the feedback is scaled by J_hat. With an
/// estimate J_hat = r J the feedback acts as wn sqrt(r), zeta sqrt(r). With |omega| <= 0.1745 rad/s the
/// gyroscopic and transport corrections are at most about J |omega| |omega_e| (2.6e-4 N m at
/// 10 mrad/s rate error). With tau_ff = 0 and omega_r = 0 (hold) the law is a PD scaled by J_hat
/// plus cancellation of omega x J omega.
///
/// Caps, in this order: the norm is scaled to at most `torque_norm_max_Nm` (direction kept), then
/// each body axis is clipped to the robot's planning torque limit (passed in by the caller).
/// Torques in N m, rates in rad/s, inertia in kg m^2.
#include "rattle/model/types.h"

namespace rattle {
namespace tube_mpc {

struct TubeMpcSettings;

struct AttitudeControlGains {
  double natural_frequency_radps{0.4};  ///< wn of the error dynamics (rad/s)
  double damping_ratio{1.0};            ///< zeta
  double torque_norm_max_Nm{0.026};     ///< norm cap (N m), applied before the per-axis clip
};

/// The gains of `attitude_control` in config/tube_mpc.yaml.
AttitudeControlGains attitudeGains(const TubeMpcSettings& settings);

/// The plan at the current time.
struct AttitudeReference {
  Eigen::Quaterniond q_world_body{Eigen::Quaterniond::Identity()};  ///< planned attitude
  model::Vec3 omega_body{model::Vec3::Zero()};                       ///< planned rate (planned body axes)
  model::Vec3 tau_body{model::Vec3::Zero()};                         ///< planned torque (planned body axes)
};

struct AttitudeCommand {
  model::Vec3 tau_body{model::Vec3::Zero()};  ///< commanded torque after both caps (N m, body axes)
  bool saturated{false};                      ///< the norm cap or the per-axis clip changed the torque
};

/// Small-angle error vector e (rad, body axes) of q relative to q_ref: the rotation vector of the
/// shorter rotation from q_ref to q, to third order (2 sin(angle/2) times the axis).
model::Vec3 attitudeError(const Eigen::Quaterniond& q_world_body, const Eigen::Quaterniond& q_ref_world_body);

/// The control law above. `inertia_diag_hat` is the current estimate [Ixx, Iyy, Izz] (positive),
/// `torque_max_body` the robot's planning torque limit per body axis (positive). Pure: no state,
/// no allocation.
AttitudeCommand attitudeControl(const AttitudeControlGains& gains, const Eigen::Quaterniond& q_world_body,
                                const model::Vec3& omega_body, const AttitudeReference& ref,
                                const model::Vec3& inertia_diag_hat, const model::Vec3& torque_max_body);

}  // namespace tube_mpc
}  // namespace rattle
