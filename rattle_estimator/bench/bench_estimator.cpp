// Benchmark of the estimator: one 62.5 Hz period (applied wrench, odometry and IMU sample) fed
// through the buffer and processed (one predict + two block updates), and the bare EKF step.
// Writes results/bench/estimator.json (run from the repository root).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "../test/estimator_test_support.h"
#include "rattle/test_support/alloc_counter.h"  // counts heap allocations in the processing loop
#include "rattle/test_support/bench_json.h"


using namespace rattle;
using namespace rattle::estimator;
using namespace rattle::estimator::testing;
using Clock = std::chrono::steady_clock;

int main() {
  const model::Scenario sc = loadScenario();
  const EstimatorSettings settings = scenarioSettings(sc);
  constexpr int kRuns = 5;
  constexpr double kDuration = 60.0;

  std::vector<double> period_us, ekf_us;
  unsigned long allocations = 0;
  size_t periods = 0;
  for (int run = 0; run < kRuns; ++run) {
    RkPlant plant(sc, 100 + run);
    const std::vector<Recorded> events = recordRun(plant, Manoeuvre{}, kDuration);
    period_us.reserve(period_us.size() + events.size() / 3);

    // Through the Estimator: wrench at t, then the samples at t + period, as delivered.
    Estimator est(settings);
    size_t i = 0;
    while (i < events.size()) {
      const size_t j = std::min(events.size(), i + 3);
      const unsigned long a0 = rattle::test_support::allocationCount();
      const auto t0 = Clock::now();
      for (size_t k = i; k < j; ++k) feedOne(est, events[k]);
      const auto t1 = Clock::now();
      allocations += rattle::test_support::allocationCount() - a0;
      period_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      ++periods;
      i = j;
    }
    est.flush();

    // The bare filter: predict over one period, odometry update, IMU update.
    ParameterEkf ekf(settings);
    model::Input u = model::Input::Zero();
    for (const Recorded& r : events) {
      if (r.kind == Recorded::Kind::kWrench) {
        u = r.wrench;
      } else if (r.kind == Recorded::Kind::kOdom) {
        if (!ekf.motionInitialised()) {
          ekf.initialiseMotion(r.odom);
          continue;
        }
        const auto t0 = Clock::now();
        ekf.predict(u, r.t - ekf.time());
        ekf.setTime(r.t);
        ekf.updateOdometry(r.odom);
        const auto t1 = Clock::now();
        ekf_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      } else if (ekf.motionInitialised() && !ekf_us.empty()) {
        const auto t0 = Clock::now();
        ekf.updateImu(r.imu, u);
        const auto t1 = Clock::now();
        ekf_us.back() += std::chrono::duration<double, std::micro>(t1 - t0).count();
      }
    }
  }
  // The first periods only fill the buffer (nothing is processed until the window has passed).
  const double median = rattle::test_support::percentile(period_us, 50.0);
  const double p99 = rattle::test_support::percentile(period_us, 99.0);
  rattle::test_support::BenchEntries entries;
  entries["estimator/update"] = {{"median_us", median},
                                 {"p99_us", p99},
                                 {"max_us", rattle::test_support::percentile(period_us, 100.0)},
                                 {"periods", static_cast<double>(periods)},
                                 {"allocations_per_period", static_cast<double>(allocations) / periods},
                                 {"target_median_us", 10.0}};
  entries["estimator/ekf_step"] = {{"median_us", rattle::test_support::percentile(ekf_us, 50.0)},
                                   {"p99_us", rattle::test_support::percentile(ekf_us, 99.0)}};
  const bool ok = rattle::test_support::writeBenchJson(entries, "estimator");
  std::printf("estimator/update: median %.2f us, p99 %.2f us, max %.2f us over %zu periods (62.5 Hz: wrench + odom + "
              "imu), %.3f allocations per period\n",
              median, p99, rattle::test_support::percentile(period_us, 100.0), periods, static_cast<double>(allocations) / periods);
  std::printf("estimator/ekf_step: median %.2f us, p99 %.2f us (predict + odometry + IMU update)\n",
              rattle::test_support::percentile(ekf_us, 50.0), rattle::test_support::percentile(ekf_us, 99.0));
  return ok ? 0 : 1;
}
