#include "rattle/estimator/settings.h"

#include <cmath>
#include <sstream>

#include "rattle/model/config.h"

namespace rattle {
namespace estimator {

using model::ConfigError;
using model::ConfigNode;

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

EstimatorSettings EstimatorSettings::load(const std::string& file) {
  const ConfigNode root = ConfigNode::loadFile(file);
  EstimatorSettings s;

  const ConfigNode prior = root["prior"];
  s.theta0 = prior.getPositiveVector("theta", 4);
  s.variance0 = prior.getPositiveVector("variance", 4);

  const ConfigNode pn = root["process_noise"];
  s.force_psd = pn.getNonNegativeVector("force_psd", 3);
  s.torque_psd = pn.getNonNegativeVector("torque_psd", 3);
  s.log_theta_psd = pn.getNonNegativeVector("log_theta_psd", 4);

  const ConfigNode mn = root["measurement_noise"];
  s.attitude_sigma = mn.getPositive("attitude_sigma");
  s.velocity_sigma = mn.getPositive("velocity_sigma");
  s.omega_sigma = mn.getPositive("omega_sigma");
  s.accel_sigma = mn.getPositive("accel_sigma");
  s.measurement_rate_hz = mn.getPositive("rate_hz");

  const ConfigNode ch = root["channels"];
  s.use_odom_omega = ch.getBool("use_odom_omega");
  s.use_imu_omega = ch.getBool("use_imu_omega");
  s.use_imu_accel = ch.getBool("use_imu_accel");

  const ConfigNode g = root["gating"];
  s.gating_enabled = g.getBool("enabled");
  s.gate_probability = g.getPositive("probability");

  const ConfigNode b = root["buffer"];
  s.buffer_window_s = b.getPositive("window");
  s.buffer_max_window_s = b.getPositive("max_window");
  s.lateness_memory_s = b.getPositive("lateness_memory");
  s.buffer_capacity = b.getInt("capacity");
  s.max_forward_jump_s = b.getPositive("max_forward_jump");
  s.resync_after_jumps = b.getInt("resync_after_jumps");

  s.max_step_s = root["integration"].getPositive("max_step");
  s.degraded_reject_fraction = root["health"].getPositive("degraded_reject_fraction");
  s.publish_rate_hz = root["node"].getPositive("publish_rate_hz");

  s.origin = file;
  s.validate(file);
  return s;
}

void EstimatorSettings::validate(const std::string& file) const {
  auto fail = [&file](const std::string& field, const std::string& expected, const std::string& got) {
    throw ConfigError(file, field, expected, got);
  };
  for (int i = 0; i < 4; ++i) {
    if (!(theta0(i) > 0.0) || !std::isfinite(theta0(i))) fail("prior.theta", "positive numbers", num(theta0(i)));
    if (!(variance0(i) > 0.0) || !std::isfinite(variance0(i)))
      fail("prior.variance", "positive numbers", num(variance0(i)));
  }
  for (int i = 0; i < 3; ++i) {
    if (!(force_psd(i) >= 0.0) || !std::isfinite(force_psd(i)))
      fail("process_noise.force_psd", "non-negative numbers", num(force_psd(i)));
    if (!(torque_psd(i) >= 0.0) || !std::isfinite(torque_psd(i)))
      fail("process_noise.torque_psd", "non-negative numbers", num(torque_psd(i)));
  }
  for (int i = 0; i < 4; ++i) {
    if (!(log_theta_psd(i) >= 0.0) || !std::isfinite(log_theta_psd(i)))
      fail("process_noise.log_theta_psd", "non-negative numbers", num(log_theta_psd(i)));
  }
  if (!(measurement_rate_hz > 0.0 && measurement_rate_hz <= 10000.0)) {
    fail("measurement_noise.rate_hz", "a rate in (0, 10000] Hz", num(measurement_rate_hz));
  }
  for (double sigma : {attitude_sigma, velocity_sigma, omega_sigma, accel_sigma}) {
    if (!(sigma > 0.0) || !std::isfinite(sigma)) fail("measurement_noise", "positive standard deviations", num(sigma));
  }
  const double ix = theta0(1), iy = theta0(2), iz = theta0(3);
  if (ix + iy < iz || iy + iz < ix || iz + ix < iy) {
    fail("prior.theta", "inertias satisfying the triangle inequalities (Ixx + Iyy >= Izz, ...)",
         num(ix) + ", " + num(iy) + ", " + num(iz));
  }
  if (!use_odom_omega && !use_imu_omega) {
    fail("channels", "at least one of use_odom_omega, use_imu_omega true", "both false");
  }
  if (!(gate_probability > 0.5 && gate_probability < 1.0)) {
    fail("gating.probability", "a probability in (0.5, 1)", num(gate_probability));
  }
  if (!(buffer_window_s > 0.0 && buffer_window_s <= 5.0)) fail("buffer.window", "a time in (0, 5] s", num(buffer_window_s));
  if (buffer_capacity < 16 || buffer_capacity > 100000) {
    fail("buffer.capacity", "an integer in [16, 100000]", std::to_string(buffer_capacity));
  }
  if (!(buffer_max_window_s >= buffer_window_s && buffer_max_window_s <= 5.0)) {
    fail("buffer.max_window", "a time in [buffer.window, 5] s", num(buffer_max_window_s));
  }
  if (!(lateness_memory_s > 0.0 && lateness_memory_s <= 600.0)) {
    fail("buffer.lateness_memory", "a time in (0, 600] s", num(lateness_memory_s));
  }
  if (!(max_forward_jump_s > buffer_max_window_s)) {
    fail("buffer.max_forward_jump", "a time larger than buffer.max_window", num(max_forward_jump_s));
  }
  if (resync_after_jumps < 1) fail("buffer.resync_after_jumps", "an integer >= 1", std::to_string(resync_after_jumps));
  if (!(max_step_s > 0.0 && max_step_s <= 0.5)) fail("integration.max_step", "a time in (0, 0.5] s", num(max_step_s));
  if (!(degraded_reject_fraction > 0.0 && degraded_reject_fraction < 1.0)) {
    fail("health.degraded_reject_fraction", "a fraction in (0, 1)", num(degraded_reject_fraction));
  }
  if (!(publish_rate_hz > 0.0 && publish_rate_hz <= 1000.0)) {
    fail("node.publish_rate_hz", "a rate in (0, 1000] Hz", num(publish_rate_hz));
  }
}

void EstimatorSettings::applyScenario(const model::Scenario& sc) {
  theta0 = sc.prior.theta0;
  variance0 = sc.prior.variance0;
  const model::SensorNoise& sn = sc.sensor_noise;
  attitude_sigma = sn.attitude_sigma;
  velocity_sigma = sn.velocity_sigma;
  omega_sigma = sn.omega_sigma;
  accel_sigma = sn.accel_sigma;
  measurement_rate_hz = sn.rate_hz;
  origin = sc.file;
  const double hold_s = 1.0 / sn.rate_hz;
  if (sc.process_noise.model == model::ProcessNoise::Model::kNone) {
    force_psd.setZero();
    torque_psd.setZero();
  } else {
    // A uniform wrench on [-s, s] has variance s^2 / 3; a Gaussian one s^2.
    const double k = sc.process_noise.model == model::ProcessNoise::Model::kBounded ? 1.0 / 3.0 : 1.0;
    force_psd = k * sc.process_noise.force_sigma.cwiseAbs2() * hold_s;
    torque_psd = k * sc.process_noise.torque_sigma.cwiseAbs2() * hold_s;
  }
  validate(sc.file);
}

model::MeasurementModel EstimatorSettings::measurementModel() const {
  model::MeasurementModel mm;
  mm.origin = origin;
  mm.rate_hz = measurement_rate_hz;
  mm.use_attitude = true;  // every odometry update uses the attitude and v_world
  mm.use_velocity = true;
  mm.use_odom_omega = use_odom_omega;
  mm.use_imu_omega = use_imu_omega;
  mm.use_imu_accel = use_imu_accel;
  mm.attitude_sigma = attitude_sigma;
  mm.velocity_sigma = velocity_sigma;
  mm.omega_sigma = omega_sigma;
  mm.accel_sigma = accel_sigma;
  mm.force_psd = force_psd;
  mm.torque_psd = torque_psd;
  mm.validate();
  return mm;
}

std::string EstimatorSettings::summary() const {
  std::ostringstream os;
  os << "theta0=[" << theta0.transpose() << "] var0=[" << variance0.transpose() << "] sigma(att,v,w,a)=("
     << attitude_sigma << ", " << velocity_sigma << ", " << omega_sigma << ", " << accel_sigma
     << ") channels(odom_w,imu_w,imu_a)=(" << use_odom_omega << use_imu_omega << use_imu_accel
     << ") gate=" << (gating_enabled ? num(gate_probability) : std::string("off")) << " window=" << buffer_window_s << "-" << buffer_max_window_s
     << " s publish=" << publish_rate_hz << " Hz";
  return os.str();
}

}  // namespace estimator
}  // namespace rattle
