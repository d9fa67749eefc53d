// Consistency of the estimator over 50 seeded runs of the Simbody simulator core (no ROS).
#include <gtest/gtest.h>

#include <cstdio>

#include "rattle/estimator/consistency.h"
#include "sim_run.h"

using namespace rattle;
using namespace rattle::estimator;
using namespace rattle::estimator::testing;

TEST(EstimatorWithSimulator, ThetaNeesOver50SeedsInsideChiSquareInterval) {
  const model::Scenario sc = loadScenario();
  const EstimatorSettings settings = scenarioSettings(sc);
  const model::Theta truth = sc.robot.params.theta();
  constexpr int kSeeds = 50;
  constexpr double kAccuracy = 1e-7;  // keeps 50 x 60 s of simulation well inside the test budget
  double sum_nees = 0.0, sum_imu_nis = 0.0, sum_odom_nis = 0.0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const RunResult r = estimate(settings, simulate(sc, static_cast<unsigned>(seed), Manoeuvre{}, false, kDuration, kAccuracy));
    const model::Theta err = r.theta - truth;
    const double n = nees<4>(err, r.cov);
    if (n > 30.0) {
      std::printf("[estimator] seed %d: NEES %.1f, error [%.4g %.4g %.4g %.4g], sigma [%.3g %.3g %.3g %.3g]\n", seed, n, err(0),
                  err(1), err(2), err(3), std::sqrt(r.cov(0, 0)), std::sqrt(r.cov(1, 1)), std::sqrt(r.cov(2, 2)),
                  std::sqrt(r.cov(3, 3)));
    }
    sum_nees += n;
    sum_imu_nis += r.mean_imu_nis;
    sum_odom_nis += r.mean_odom_nis;
  }
  const double mean_nees = sum_nees / kSeeds;
  // N * mean NEES ~ chi^2(4 N) for a consistent filter: two-sided 95 % interval.
  const double lo = chiSquareQuantile(0.025, 4.0 * kSeeds) / kSeeds;
  const double hi = chiSquareQuantile(0.975, 4.0 * kSeeds) / kSeeds;
  std::printf("[estimator] mean theta NEES over %d seeds: %.3f (95 %% interval [%.3f, %.3f]); mean NIS imu %.3f, "
              "odom %.3f (dof 6)\n",
              kSeeds, mean_nees, lo, hi, sum_imu_nis / kSeeds, sum_odom_nis / kSeeds);
  EXPECT_GE(mean_nees, lo);
  EXPECT_LE(mean_nees, hi);
  // The innovations are consistent too: ~190 000 samples per block, so the mean NIS is known to
  // well under 1 %; 3 % allows for the first seconds, when the linearisation is coarsest.
  EXPECT_NEAR(sum_imu_nis / kSeeds, 6.0, 0.18);
  EXPECT_NEAR(sum_odom_nis / kSeeds, 6.0, 0.18);
}

