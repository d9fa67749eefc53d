#pragma once
/// \file
/// The estimator's measurement model: which channels the parameter estimator uses, their white
/// noise, the rate at which it processes them and the process noise it assumes. It is produced by
/// the estimator's settings (rattle_estimator: EstimatorSettings::measurementModel(), filled from
/// the scenario by applyScenario) and consumed by whoever predicts what the estimator will learn
/// (the local planner's Fisher information), so that both use one and the same model.
///
/// Channels (all sampled at rate_hz, independent white Gaussian noise):
/// - odometry attitude, small-angle error per body axis (sigma_phi, rad);
/// - odometry velocity v_world (sigma_v, m/s);
/// - angular rate omega_body from the odometry and/or the IMU (sigma_omega, rad/s; each channel
///   used counts as one independent measurement, as the estimator treats it);
/// - IMU linear acceleration a = F_body / m in body axes (sigma_a, m/s^2).
/// Process noise: white body force and torque with power spectral densities q_F (N^2 s) and
/// q_tau (N^2 m^2 s) per body axis.
///
/// motionFilterGains() gives the gains of the filter of the motion states alone (theta known):
/// the information the estimator extracts about theta is carried by the innovations of that
/// filter (see rattle_local_planner/include/rattle/local_planner/information.h).
#include <array>
#include <string>
#include <vector>

#include "rattle/model/types.h"

namespace rattle {
namespace model {

struct MeasurementModel {
  std::string origin{"<measurement model>"};  ///< file it was built from (for error messages)
  double rate_hz{0.0};                        ///< samples per second of every channel; 0 = not set

  bool use_attitude{true};     ///< odometry attitude
  bool use_velocity{true};     ///< odometry v_world
  bool use_odom_omega{false};  ///< odometry omega_body
  bool use_imu_omega{true};    ///< IMU omega_body
  bool use_imu_accel{true};    ///< IMU linear acceleration

  double attitude_sigma{0.0};  ///< rad
  double velocity_sigma{0.0};  ///< m/s
  double omega_sigma{0.0};     ///< rad/s
  double accel_sigma{0.0};     ///< m/s^2

  Vec3 force_psd{Vec3::Zero()};   ///< N^2 s per body axis
  Vec3 torque_psd{Vec3::Zero()};  ///< N^2 m^2 s per body axis

  /// Throws ConfigError(origin, field, ...) when a value is missing or out of range.
  void validate() const;

  /// Information weights per sample, 1/sigma^2 summed over the channels used (0 if none).
  double attitudeWeight() const { return use_attitude ? 1.0 / (attitude_sigma * attitude_sigma) : 0.0; }
  double velocityWeight() const { return use_velocity ? 1.0 / (velocity_sigma * velocity_sigma) : 0.0; }
  double omegaWeight() const {
    return ((use_odom_omega ? 1.0 : 0.0) + (use_imu_omega ? 1.0 : 0.0)) / (omega_sigma * omega_sigma);
  }
  double accelWeight() const { return use_imu_accel ? 1.0 / (accel_sigma * accel_sigma) : 0.0; }

  /// Continuous-time gains (1/s) of the theta-known motion filter, averaged over one plan step.
  struct Gains {
    double velocity{0.0};  ///< K_v per world axis: d vhat/dt = K_v (v - vhat)
    /// Per body axis i, entries 4 i .. 4 i + 3: K_phiphi, K_phiomega, K_omegaphi, K_omegaomega of
    /// d [phihat, omegahat]/dt = ... + K ([phi, omega] - [phihat, omegahat]).
    std::array<double, 12> attitude{};
  };
  /// Runs the covariance recursion of that filter at rate_hz exactly as the estimator does
  /// (initialised with the measurement variances, then per sample: predict with the process noise,
  /// update with every channel used) for `tracked_s` seconds (capped at 600 s; +inf = steady
  /// state), then over `steps` plan steps of `step_s`, and returns the gain K = P H^T R^-1 rate_hz
  /// averaged over each step. Per axis and decoupled: velocity per world axis (random walk with
  /// PSD mean(q_F) / m^2), attitude and rate per body axis (phi' = omega, omega' = noise with PSD
  /// q_tau,i / I_i^2); the gyroscopic and frame-rotation couplings are neglected in the gains
  /// only (they are slow against the filter bandwidths and the axes are nearly alike).
  std::vector<Gains> motionFilterGains(const Theta& theta, double tracked_s, double step_s, int steps) const;
};

}  // namespace model
}  // namespace rattle
