#include "rattle/model/measurement.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Core>
#include <Eigen/LU>

#include "rattle/model/config.h"

namespace rattle {
namespace model {

namespace {
std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
constexpr double kMaxTrackedS = 600.0;
}  // namespace

void MeasurementModel::validate() const {
  auto fail = [this](const std::string& field, const std::string& expected, const std::string& got) {
    throw ConfigError(origin, field, expected, got);
  };
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) fail("measurement_noise.rate_hz", "a positive rate (Hz)", num(rate_hz));
  const std::pair<const char*, double> sig[] = {{"measurement_noise.attitude_sigma", attitude_sigma},
                                                {"measurement_noise.velocity_sigma", velocity_sigma},
                                                {"measurement_noise.omega_sigma", omega_sigma},
                                                {"measurement_noise.accel_sigma", accel_sigma}};
  for (const auto& s : sig) {
    if (!(s.second > 0.0) || !std::isfinite(s.second)) fail(s.first, "a positive standard deviation", num(s.second));
  }
  for (int i = 0; i < 3; ++i) {
    if (!(force_psd(i) >= 0.0) || !std::isfinite(force_psd(i)))
      fail("process_noise.force_psd", "non-negative numbers", num(force_psd(i)));
    if (!(torque_psd(i) >= 0.0) || !std::isfinite(torque_psd(i)))
      fail("process_noise.torque_psd", "non-negative numbers", num(torque_psd(i)));
  }
  if (!use_odom_omega && !use_imu_omega) fail("channels", "at least one angular-rate channel", "none");
}

std::vector<MeasurementModel::Gains> MeasurementModel::motionFilterGains(const Theta& theta, double tracked_s,
                                                                         double step_s, int steps) const {
  validate();
  using Mat2 = Eigen::Matrix2d;
  const double h = 1.0 / rate_hz;
  const double wv = velocityWeight(), wa = attitudeWeight(), ww = omegaWeight();
  const double qv = force_psd.mean() / (theta(0) * theta(0)) * h;  // per-sample velocity variance
  Mat2 Hinfo = Mat2::Zero();                                        // H^T R^-1 H of one sample
  Hinfo(0, 0) = wa;
  Hinfo(1, 1) = ww;
  // Initialisation as the estimator's initialiseMotion: the variances of one measurement.
  double pv = velocity_sigma * velocity_sigma;
  Mat2 pa[3];
  for (auto& p : pa) p = Eigen::Vector2d(attitude_sigma * attitude_sigma, omega_sigma * omega_sigma).asDiagonal();
  Mat2 A;
  A << 1.0, h, 0.0, 1.0;
  Mat2 Q[3];
  for (int i = 0; i < 3; ++i) {
    Q[i] = Mat2::Zero();
    Q[i](1, 1) = torque_psd(i) / (theta(1 + i) * theta(1 + i)) * h;
  }
  auto velocityStep = [&]() { pv = 1.0 / (1.0 / (pv + qv) + wv); };
  auto attitudeStep = [&](int i) {
    const Mat2 prior = A * pa[i] * A.transpose() + Q[i];
    pa[i] = (prior.inverse() + Hinfo).inverse();
    pa[i] = 0.5 * (pa[i] + pa[i].transpose());
  };
  auto sample = [&](Gains* acc) {
    velocityStep();
    if (acc) acc->velocity += pv * wv * rate_hz;
    for (int i = 0; i < 3; ++i) {
      attitudeStep(i);
      if (acc) {
        const Mat2 K = pa[i] * Eigen::Vector2d(wa, ww).asDiagonal() * rate_hz;
        acc->attitude[4 * i + 0] += K(0, 0);
        acc->attitude[4 * i + 1] += K(0, 1);
        acc->attitude[4 * i + 2] += K(1, 0);
        acc->attitude[4 * i + 3] += K(1, 1);
      }
    }
  };
  const double pre = std::isfinite(tracked_s) ? std::min(std::max(tracked_s, 0.0), kMaxTrackedS) : kMaxTrackedS;
  const long n_pre = std::lround(pre * rate_hz);
  // The warm-up (the samples before the plan starts). An axis's attitude covariance reaches the
  // filter's steady state, after which a sample leaves it exactly as it was: from there on only
  // the velocity variance (which converges far more slowly) is stepped. The same numbers as
  // stepping everything (MeasurementModel.MotionFilterGainsSkipSettledAxes in rattle_local_planner's tests); for a 600 s track on the ISS
  // scenarios the axes settle after about 22,000 of the 37,500 samples.
  bool settled[3] = {false, false, false};
  long j_pre = 0;
  for (; j_pre < n_pre && !(settled[0] && settled[1] && settled[2]); ++j_pre) {
    velocityStep();
    for (int i = 0; i < 3; ++i) {
      if (settled[i]) continue;
      const Mat2 before = pa[i];
      attitudeStep(i);
      settled[i] = pa[i] == before;
    }
  }
  for (; j_pre < n_pre; ++j_pre) velocityStep();
  std::vector<Gains> out(static_cast<size_t>(std::max(steps, 0)));
  // Samples at t = j h (j = 1, 2, ...) after the plan start, assigned to the step that holds them.
  long j = 1;
  for (int k = 0; k < steps; ++k) {
    Gains& g = out[static_cast<size_t>(k)];
    int n = 0;
    while (static_cast<double>(j) * h <= (k + 1) * step_s + 1e-12) {
      sample(&g);
      ++n;
      ++j;
    }
    if (n > 0) {
      g.velocity /= n;
      for (double& a : g.attitude) a /= n;
    }
  }
  return out;
}

}  // namespace model
}  // namespace rattle
