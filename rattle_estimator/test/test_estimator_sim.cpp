// Estimator against the Simbody simulator core in one process (no ROS), fixed seeds: accuracy
// from the flight prior, out-of-order delivery, and applied versus commanded wrench under
// saturation. (NEES over 50 seeds: test_estimator_nees.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "rattle/estimator/consistency.h"
#include "sim_run.h"

using namespace rattle;
using namespace rattle::estimator;
using namespace rattle::estimator::testing;

TEST(EstimatorWithSimulator, LearnsAstrobeeFromFlightPriorIn60s) {
  const model::Scenario sc = loadScenario();
  const EstimatorSettings settings = scenarioSettings(sc);
  ASSERT_EQ(settings.theta0, (model::Theta() << 15.0, 0.1, 0.1, 0.1).finished());
  ASSERT_EQ(settings.variance0, (model::Theta() << 15.0, 0.005, 0.005, 0.005).finished());
  const std::vector<Recorded> events = simulate(sc, 1, Manoeuvre{});
  const RunResult r = estimate(settings, events);
  const model::Theta truth = sc.robot.params.theta();
  const model::Theta rel = (r.theta - truth).cwiseQuotient(truth).cwiseAbs();
  std::printf("[estimator] theta = [%.4f %.5f %.5f %.5f], truth [%.4f %.5f %.5f %.5f]\n", r.theta(0), r.theta(1),
              r.theta(2), r.theta(3), truth(0), truth(1), truth(2), truth(3));
  std::printf("[estimator] relative error [%.3f %.3f %.3f %.3f] %%, sigma [%.2e %.2e %.2e %.2e]\n", 100 * rel(0),
              100 * rel(1), 100 * rel(2), 100 * rel(3), std::sqrt(r.cov(0, 0)), std::sqrt(r.cov(1, 1)),
              std::sqrt(r.cov(2, 2)), std::sqrt(r.cov(3, 3)));
  std::printf("[estimator] mean NIS imu %.3f (dof 6), odom %.3f (dof 6); used %lu, gated %lu\n", r.mean_imu_nis,
              r.mean_odom_nis, static_cast<unsigned long>(r.counters.measurementsUsed()),
              static_cast<unsigned long>(r.counters.measurementsRejected()));
  EXPECT_LE(rel(0), 0.02);
  for (int i = 1; i < 4; ++i) EXPECT_LE(rel(i), 0.05) << "inertia " << i;
  for (int i = 0; i < 4; ++i) EXPECT_LE(std::fabs(r.theta(i) - truth(i)), 3.0 * std::sqrt(r.cov(i, i))) << "param " << i;
  // Every sample was used: 62.5 Hz odometry and IMU for 60 s (first odometry initialises).
  EXPECT_EQ(r.counters.odom_used + r.counters.odom_gated, 3750u);
  EXPECT_EQ(r.counters.imu_used + r.counters.imu_gated, 3750u);
  EXPECT_LT(r.counters.measurementsRejected(), 10u);
}

TEST(EstimatorWithSimulator, OutOfOrderDeliveryGivesTheOrderedEstimate) {
  const model::Scenario sc = loadScenario();
  const EstimatorSettings settings = scenarioSettings(sc);
  ASSERT_GT(settings.buffer_window_s, 0.2);
  const std::vector<Recorded> events = simulate(sc, 7, Manoeuvre{});
  Estimator ordered(settings);
  EXPECT_EQ(feed(ordered, events), 0);
  for (unsigned shuffle_seed : {1u, 2u, 3u}) {
    const std::vector<Recorded> late = shuffled(events, 0.2, shuffle_seed);
    // The delivery really is out of order.
    int inversions = 0;
    for (size_t i = 1; i < late.size(); ++i) inversions += late[i].t < late[i - 1].t;
    EXPECT_GT(inversions, 1000);
    Estimator est(settings);
    EXPECT_EQ(feed(est, late), 0);
    EXPECT_EQ(est.snapshot().theta, ordered.snapshot().theta);
    EXPECT_EQ(est.snapshot().covariance, ordered.snapshot().covariance);
    EXPECT_EQ(est.counters().measurementsUsed(), ordered.counters().measurementsUsed());
  }
  // Processing in arrival order instead (no buffer) is measurably different: the buffer matters.
  EstimatorSettings no_buffer = settings;
  no_buffer.buffer_window_s = 1e-6;
  no_buffer.buffer_max_window_s = 1e-6;  // a fixed window: no adaptation to the observed lateness
  Estimator naive(no_buffer);
  const int refused = feed(naive, shuffled(events, 0.2, 1));
  EXPECT_GT(refused, 1000);  // late samples are now older than what was processed
  EXPECT_NE(naive.snapshot().theta, ordered.snapshot().theta);
}

// Odometry on a slower link than the IMU and the applied wrench (a relay with 300-400 ms of
// latency, beyond the 0.25 s reorder margin): with a fixed window most of it arrives behind what
// was already processed and is refused; the window that follows the observed lateness keeps all
// but the first samples and gives the estimate of ordered delivery.
TEST(EstimatorWithSimulator, LaggingOdometryStreamWidensTheWindowInsteadOfBeingRefused) {
  const model::Scenario sc = loadScenario();
  const EstimatorSettings settings = scenarioSettings(sc);
  ASSERT_LT(settings.buffer_window_s, 0.3);
  ASSERT_GT(settings.buffer_max_window_s, 0.4 + settings.buffer_window_s);
  const std::vector<Recorded> events = simulate(sc, 5, Manoeuvre{});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(0.0, 0.1);
  std::vector<std::pair<double, size_t>> arrival;
  size_t odom = 0;
  for (size_t i = 0; i < events.size(); ++i) {
    const bool is_odom = events[i].kind == Recorded::Kind::kOdom;
    odom += is_odom;
    arrival.emplace_back(events[i].t + (is_odom ? 0.3 + jitter(rng) : 0.0), i);
  }
  std::sort(arrival.begin(), arrival.end());
  std::vector<Recorded> late;
  for (const auto& a : arrival) late.push_back(events[a.second]);

  Estimator ordered(settings);
  ASSERT_EQ(feed(ordered, events), 0);
  EstimatorSettings fixed = settings;
  fixed.buffer_max_window_s = fixed.buffer_window_s;
  Estimator fixed_window(fixed), adaptive(settings);
  const int refused_fixed = feed(fixed_window, late);
  const int refused_adaptive = feed(adaptive, late);
  std::printf("[estimator] odometry 300-400 ms late: refused %d of %zu with a fixed %.2f s window, %d with the "
              "adaptive one (window %.3f s, max lateness %.3f s)\n", refused_fixed, odom, fixed.buffer_window_s,
              refused_adaptive, adaptive.reorderWindow(), adaptive.maxLateness());
  EXPECT_GT(refused_fixed, static_cast<int>(odom / 2));
  EXPECT_EQ(static_cast<uint64_t>(refused_fixed), fixed_window.counters().rejected_too_old);
  // Only samples before the lateness was first seen (at most 0.4 s of odometry) are refused.
  EXPECT_LE(refused_adaptive, static_cast<int>(0.4 * sc.sensor_noise.rate_hz) + 1);
  EXPECT_GT(adaptive.reorderWindow(), 0.3 + settings.buffer_window_s);
  EXPECT_LE(adaptive.reorderWindow(), settings.buffer_max_window_s);
  const model::Theta d = adaptive.snapshot().theta - ordered.snapshot().theta;
  std::printf("[estimator] adaptive - ordered estimate, in sigma of the ordered one: %.4f %.4f %.4f %.4f\n",
              d(0) / std::sqrt(ordered.snapshot().covariance(0, 0)), d(1) / std::sqrt(ordered.snapshot().covariance(1, 1)),
              d(2) / std::sqrt(ordered.snapshot().covariance(2, 2)), d(3) / std::sqrt(ordered.snapshot().covariance(3, 3)));
  // The 4 refused samples and the later processing of the rest move the estimate by a small part of
  // its sigma. Measured (same seeds): at most 0.081 sigma on x86-64 (-0.034, 0.075, 0.000, -0.081)
  // and 0.173 sigma on arm64 under qemu (Ixx 0.173, Izz 0.151; fused multiply-adds change the
  // rounding over the 3750 updates); the bound is 0.25 sigma.
  for (int i = 0; i < 4; ++i) {
    EXPECT_LE(std::fabs(d(i)), 0.25 * std::sqrt(ordered.snapshot().covariance(i, i))) << "param " << i;
  }
  EXPECT_GE(adaptive.counters().odom_used + adaptive.counters().odom_gated + refused_adaptive, odom);
}

TEST(EstimatorWithSimulator, AppliedWrenchBeatsCommandedUnderSaturation) {
  const model::Scenario sc = loadScenario();
  const EstimatorSettings settings = scenarioSettings(sc);
  const model::Theta truth = sc.robot.params.theta();
  // Commands beyond the actuator limits (0.85 / 0.41 / 0.41 N, 0.085 / 0.041 / 0.041 N m) on y, z.
  Manoeuvre hard;
  hard.force_amp = model::Vec3(0.3, 0.6, 0.6);
  hard.torque_amp = model::Vec3(0.03, 0.06, 0.06);
  const std::vector<Recorded> applied = simulate(sc, 3, hard, false);
  const std::vector<Recorded> commanded = simulate(sc, 3, hard, true);
  int saturated = 0, wrenches = 0;
  for (size_t i = 0; i < applied.size(); ++i) {
    if (applied[i].kind != Recorded::Kind::kWrench) continue;
    ++wrenches;
    saturated += (applied[i].wrench - commanded[i].wrench).norm() > 1e-9;
  }
  EXPECT_GT(saturated, wrenches / 5);  // saturation is active a good part of the time

  const RunResult ra = estimate(settings, applied);
  const RunResult rc = estimate(settings, commanded);
  const model::Theta ea = (ra.theta - truth).cwiseQuotient(truth).cwiseAbs();
  const model::Theta ec = (rc.theta - truth).cwiseQuotient(truth).cwiseAbs();
  std::printf("[estimator] saturation: relative error applied [%.3f %.3f %.3f %.3f] %%, commanded "
              "[%.1f %.1f %.1f %.1f] %%; gated applied %lu, commanded %lu\n",
              100 * ea(0), 100 * ea(1), 100 * ea(2), 100 * ea(3), 100 * ec(0), 100 * ec(1), 100 * ec(2), 100 * ec(3),
              static_cast<unsigned long>(ra.counters.measurementsRejected()),
              static_cast<unsigned long>(rc.counters.measurementsRejected()));
  EXPECT_LE(ea(0), 0.02);
  for (int i = 1; i < 4; ++i) EXPECT_LE(ea(i), 0.05);
  // With the commanded wrench the filter explains saturated accelerations with a wrong mass and
  // inertia: clearly worse, and confidently wrong (truth far outside its 3 sigma).
  EXPECT_GT(ec.maxCoeff(), 5.0 * ea.maxCoeff());
  EXPECT_GT(ec.maxCoeff(), 0.05);
  const model::Theta err_c = rc.theta - truth;
  EXPECT_GT(nees<4>(err_c, rc.cov), chiSquareQuantile(0.999, 4));
}
