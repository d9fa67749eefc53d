#pragma once
// Shared by the tests and the benchmark: the ISS two-walls scenario with a hand-made global plan
// that slaloms between the walls (waypoints at 0.05 m/s, attitude held), and a request builder.
#include <string>
#include <vector>

#include "rattle/local_planner/local_planner.h"
#include "rattle/model/measurement.h"
#include "rattle/model/scenario.h"

namespace rattle {
namespace local_planner {
namespace iss {

inline std::string sourcePath(const std::string& rel) {
#ifdef RATTLE_SOURCE_DIR
  return std::string(RATTLE_SOURCE_DIR) + "/" + rel;
#else
  return rel;
#endif
}

/// Global plan through the channel between the two walls, starting at t = 0 at the scenario start.
inline ReferenceTrajectory issReference(const model::Scenario& sc, double speed = 0.05) {
  const std::vector<Vec3> wp = {sc.start.position_world, {10.45, -9.3, 4.8}, {10.45, -8.75, 4.9},
                                {11.0, -8.75, 5.0},      {11.0, -8.2, 5.1},  sc.goal.pose.position_world};
  ReferenceTrajectory ref;
  double t = 0.0;
  for (size_t i = 0; i + 1 < wp.size(); ++i) {
    const Vec3 d = wp[i + 1] - wp[i];
    const double T = d.norm() / speed;
    const Vec3 v = d / T;
    const int steps = static_cast<int>(std::ceil(T / 0.5));
    for (int s = 0; s < steps; ++s) {
      const double a = static_cast<double>(s) / steps;
      ref.add(t + a * T, model::makeState(wp[i] + a * d, v, sc.start.world_q_body, Vec3::Zero()));
    }
    t += T;
  }
  ref.add(t, model::makeState(wp.back(), Vec3::Zero(), sc.goal.pose.world_q_body, Vec3::Zero()));
  return ref;
}

/// The estimator's measurement model for the scenario, as EstimatorSettings::applyScenario makes it
/// with the default channels of config/estimator.yaml (odometry attitude and v_world, IMU rate and
/// acceleration; the local planner does not depend on the estimator component, so it is built here).
inline model::MeasurementModel issMeasurementModel(const model::Scenario& sc) {
  model::MeasurementModel mm;
  mm.origin = sc.file;
  const model::SensorNoise& sn = sc.sensor_noise;
  mm.rate_hz = sn.rate_hz;
  mm.attitude_sigma = sn.attitude_sigma;
  mm.velocity_sigma = sn.velocity_sigma;
  mm.omega_sigma = sn.omega_sigma;
  mm.accel_sigma = sn.accel_sigma;
  if (sc.process_noise.model != model::ProcessNoise::Model::kNone) {
    const double k = sc.process_noise.model == model::ProcessNoise::Model::kBounded ? 1.0 / 3.0 : 1.0;
    mm.force_psd = k * sc.process_noise.force_sigma.cwiseAbs2() / sn.rate_hz;
    mm.torque_psd = k * sc.process_noise.torque_sigma.cwiseAbs2() / sn.rate_hz;
  }
  return mm;
}

/// Request at time t0 starting on the reference, with the estimator's prior as the estimate.
inline PlanRequest issRequest(const model::Scenario& sc, const ReferenceTrajectory& ref, double t0) {
  PlanRequest r;
  r.t0_s = t0;
  r.x0 = ref.sample(t0);
  r.theta_hat = sc.prior.theta0;
  r.covariance = sc.prior.variance0.asDiagonal();
  r.reference = &ref;
  r.world = sc.world;
  r.world.robot_radius = sc.robot.collision_radius;
  return r;
}

}  // namespace iss
}  // namespace local_planner
}  // namespace rattle
