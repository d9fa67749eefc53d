#pragma once
/// \file
/// Settings of the augmented-state parameter EKF, loaded once from config/estimator.yaml.
/// Every field has a unit; a bad value throws model::ConfigError naming the file and the field.
#include <string>

#include "rattle/model/measurement.h"
#include "rattle/model/scenario.h"
#include "rattle/model/types.h"

namespace rattle {
namespace estimator {

struct EstimatorSettings {
  // Prior on theta = [m (kg), Ixx, Iyy, Izz (kg m^2)]: mean and variance (SI units squared).
  model::Theta theta0{(model::Theta() << 15.0, 0.1, 0.1, 0.1).finished()};
  model::Theta variance0{(model::Theta() << 15.0, 0.005, 0.005, 0.005).finished()};

  // Process noise as power spectral densities of a white body wrench (the wrench the applied-wrench
  // topic does not see) and of a random walk on log(theta).
  model::Vec3 force_psd{model::Vec3::Constant(1.6e-10)};   ///< N^2 s, per body axis
  model::Vec3 torque_psd{model::Vec3::Constant(1.6e-12)};  ///< N^2 m^2 s, per body axis
  model::Theta log_theta_psd{model::Theta::Zero()};        ///< 1/s, random walk of log(theta)

  // Measurement noise standard deviations (white, Gaussian).
  double attitude_sigma{1e-3};  ///< rad, small-angle attitude error per body axis (odometry)
  double velocity_sigma{2.2e-3};  ///< m/s, v_world (odometry)
  double omega_sigma{1e-3};     ///< rad/s, omega_body (IMU and/or odometry)
  double accel_sigma{2.2e-3};   ///< m/s^2, linear acceleration in body axes (IMU)
  double measurement_rate_hz{62.5};  ///< Hz, samples per second of odometry and IMU (each)

  // Which measurement channels are used. The odometry and IMU angular rates of the simulator are
  // the same sample, so by default only the IMU one is used (using both would count it twice).
  bool use_odom_omega{false};
  bool use_imu_omega{true};
  bool use_imu_accel{true};

  // Outlier gating: a measurement block whose NIS exceeds the chi-square quantile of
  // `gate_probability` (dof = block size) is rejected and counted.
  bool gating_enabled{true};
  double gate_probability{0.9999};

  // Time-ordered buffer: events are processed once they are `buffer_window_s` plus the observed
  // lateness older than the newest stamp received, so any delivery shuffled within that window is
  // processed in stamp order. The lateness of a sample is how far its stamp is behind the newest one
  // when it arrives (a stream on a slower link: odometry relayed with 200 ms of latency arrives that
  // much behind the IMU); the window follows its recent peak, which decays with the time constant
  // `lateness_memory_s`, up to `buffer_max_window_s` (= buffer_window_s: a fixed window).
  double buffer_window_s{0.25};       ///< s, reorder margin beyond the observed lateness (the smallest window)
  double buffer_max_window_s{1.0};    ///< s, largest window (a sample later than this is always refused)
  double lateness_memory_s{10.0};     ///< s, time constant of the observed lateness peak (stamp time)
  int buffer_capacity{512};           ///< events held at most (oldest are processed when full)
  double max_forward_jump_s{2.0};     ///< s; a stamp further ahead of the newest one is a clock jump
  int resync_after_jumps{20};         ///< consecutive clock-jump rejections before re-synchronising
  double max_step_s{0.02};            ///< s, longest RK4 step of the prediction

  // Health: DEGRADED when the recent fraction of rejected measurements exceeds this.
  double degraded_reject_fraction{0.2};

  // Node only.
  double publish_rate_hz{10.0};  ///< Hz, estimate publication rate

  /// Loads and validates config/estimator.yaml; throws model::ConfigError (file and field).
  static EstimatorSettings load(const std::string& file);

  /// Throws model::ConfigError (with `file`) when a value is out of range; load() calls it.
  void validate(const std::string& file) const;

  /// Takes the prior (theta0, P0) and the noise levels from a scenario: the sensor noise becomes
  /// R, and the simulator's process wrench (held for one sensor period) becomes the PSD
  /// sigma^2 / rate.
  void applyScenario(const model::Scenario& scenario);

  /// The measurement model this filter uses (channels, noise, rate, process noise), for the
  /// planners that predict what the filter will learn. `origin` names the settings file.
  model::MeasurementModel measurementModel() const;
  std::string origin{"<estimator settings>"};  ///< file the settings came from (set by load)

  /// One-line summary for the log.
  std::string summary() const;
};

}  // namespace estimator
}  // namespace rattle
