// The estimator's processing loop does not touch the heap: the global operator new is replaced
// to count allocations while one minute of samples is fed, shuffled, through buffer and filter.
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "estimator_test_support.h"
#include "rattle/test_support/alloc_counter.h"


using namespace rattle;
using namespace rattle::estimator;
using namespace rattle::estimator::testing;

TEST(EstimatorNoAlloc, FeedingAndProcessingDoNotAllocate) {
  const model::Scenario sc = loadScenario();
  const EstimatorSettings settings = scenarioSettings(sc);
  RkPlant plant(sc, 21);
  std::vector<Recorded> events = shuffled(recordRun(plant, Manoeuvre{}, 60.0), 0.2, 4);
  // Some inputs that are rejected or gated on the way.
  events[500].odom.v_world.x() = std::nan("");
  events[900].imu.accel_body.x() += 1.0;
  Estimator est(settings);
  const unsigned long before = rattle::test_support::allocationCount();
  for (const Recorded& r : events) feedOne(est, r);
  est.flush();
  est.reset();
  const EstimatorCounters& c = est.counters();
  const unsigned long during = rattle::test_support::allocationCount() - before;
  EXPECT_EQ(during, 0u);
  EXPECT_GT(c.measurementsUsed(), 7000u);
  // The counter does see allocations, so the check above can fail.
  const unsigned long a0 = rattle::test_support::allocationCount();
  std::vector<double> v(10);
  EXPECT_GT(rattle::test_support::allocationCount(), a0);
}
