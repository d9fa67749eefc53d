#pragma once
/// \file
/// Typed settings of the tube MPC and attitude controller, loaded from config/tube_mpc.yaml.
/// Units are SI; every field is validated and a bad value throws model::ConfigError naming the
/// file and the field.
#include <string>

#include "rattle/model/config.h"
#include "rattle/model/enum_names.h"
#include "rattle/model/scenario.h"
#include "rattle/model/types.h"

namespace rattle {
namespace tube_mpc {

/// How the per-world-axis force box of the translational MPC is derived from the robot's
/// per-body-axis limit f_max (the command is rotated into the body frame before it is applied).
enum class WorldForceLimit {
  kInscribed,  ///< min(f_max) / sqrt(3): no body-axis limit is exceeded for any attitude
  kBodyBox,    ///< f_max itself: exact only when body and world axes coincide up to permutation
};
const model::EnumNames<WorldForceLimit>& worldForceLimitNames();  ///< inscribed, body_box

struct TubeMpcSettings {
  // controller
  double dt_s{0.2};             ///< MPC and ancillary step (s); the tube is certified for this step
  int horizon_steps{25};        ///< N (horizon N dt = 5 s), at most kMaxHorizon
  double wrench_rate_hz{62.5};  ///< rate at which the held wrench is published (node)
  WorldForceLimit world_force_limit{WorldForceLimit::kInscribed};

  // nominal MPC weights (per axis): stage (z - r)' diag(q_pos, q_vel) (z - r) + r_force (v - F_ref)^2
  double q_position{100.0};
  double q_velocity{5.0};
  double r_force{0.1};
  double p_position{1000.0};  ///< terminal weight on position
  double p_velocity{50.0};    ///< terminal weight on velocity

  // ancillary LQR weights (per axis) for K
  double lqr_q_position{5.0};
  double lqr_q_velocity{2.0};
  double lqr_r_force{0.5};

  // disturbance set W (per axis box)
  double sigma_multiplier{2.0};                            ///< W covers m in [m_hat - k sigma, m_hat + k sigma]
  double min_mass_kg{1.0};                                 ///< lower clamp of m_hat - k sigma
  model::Vec3 force_floor_N{model::Vec3::Constant(5e-4)};  ///< additive process-noise force bound per world axis
  /// W also covers the scenario's actuator force error (model::ActuatorUncertainty, scale and white
  /// fraction) at sigma_multiplier sigma, per world axis at that axis' limit: actuator_force_bound_N,
  /// derived by applyScenario (0 without a scenario or with this false).
  bool actuator_error_in_w{true};
  model::Vec3 actuator_force_bound_N{model::Vec3::Zero()};
  double position_floor_m{0.0};                            ///< additive one-step position disturbance bound
  double velocity_floor_mps{0.0};                          ///< additive one-step velocity disturbance bound
  /// When the tube for sigma_multiplier leaves no nominal input, use the largest multiplier
  /// k' < sigma_multiplier that does (reported as reduced coverage); false: reject the estimate.
  bool allow_reduced_coverage{true};
  double min_nominal_force_fraction{0.1};  ///< tightened box must keep this fraction of F_max

  // mRPI
  double mrpi_epsilon{0.005};            ///< epsilon relative to W (Z <= F_inf (+) epsilon W)
  double tube_min_update_period_s{1.0};  ///< estimates arriving faster are deferred

  // QP
  int qp_max_iterations{200};

  // attitude control (attitude_control.h): plan torque feedforward + feedback scaled by J_hat
  double attitude_natural_frequency_radps{0.4};  ///< wn of the attitude error dynamics
  double attitude_damping_ratio{1.0};            ///< zeta of the attitude error dynamics
  double torque_norm_max_Nm{0.026};              ///< the torque norm is scaled to this (then per-axis clip)

  // node inputs
  double odom_timeout_s{0.5};          ///< odometry older than this is stale
  bool plan_fallback_to_global{true};  ///< track the global plan when there is no local plan
  /// A late plan is delayed by up to this much to match the robot's state on arrival
  /// (alignmentDelay in plan.h); 0: plans are tracked at their own times.
  double plan_alignment_max_delay_s{5.0};
  double plan_alignment_velocity_weight_s{1.0};  ///< s, weight of the velocity error against the position error

  // the robot's limits (applyScenario)
  model::Vec3 force_max_body_N{model::Vec3::Constant(0.15)};     ///< planning_force_max of the robot file
  model::Vec3 torque_max_body_Nm{model::Vec3::Constant(0.015)};  ///< planning_torque_max of the robot file

  /// Loads and validates `file`; throws model::ConfigError naming the file and field.
  static TubeMpcSettings load(const std::string& file);
  /// The robot's facts: its planning force and torque limits and (actuator_error_in_w) the force
  /// bound of its actuator error, k sqrt(max_i scale_sigma_i^2 + noise_fraction^2) times the world
  /// force limit per axis. Throws std::invalid_argument when
  /// torque_norm_max would cut a torque the planner may plan (below |planning_torque_max|).
  void applyScenario(const model::Scenario& scenario);
  /// worldForceLimit(*this, force_max_body_N).
  model::Vec3 worldForceLimitForRobot() const;
  /// The same from an already parsed file (e.g. one a node patched with live-tuned values).
  static TubeMpcSettings fromConfig(const model::ConfigNode& root);
  /// One-line summary for logs.
  std::string summary() const;
};

/// Per-world-axis force limit (N) used by the translational MPC for the robot's body limit.
model::Vec3 worldForceLimit(const TubeMpcSettings& s, const model::Vec3& planning_force_max_body);

}  // namespace tube_mpc
}  // namespace rattle
