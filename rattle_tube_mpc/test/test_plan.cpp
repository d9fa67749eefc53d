// Plan resampling.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rattle/tube_mpc/plan.h"

using namespace rattle::tube_mpc;
using rattle::model::Vec3;

namespace {

// A cubic motion r(t) = a + b t + c t^2 + d t^3 sampled every 0.3 s (force = m r'' at the row).
Plan cubicPlan(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, double t0, int rows) {
  Plan p;
  for (int i = 0; i < rows; ++i) {
    const double t = 0.3 * i;
    PlanPoint q;
    q.t_s = t0 + t;
    q.r_world = a + b * t + c * t * t + d * t * t * t;
    q.v_world = b + 2 * c * t + 3 * d * t * t;
    q.force_world = Vec3::Constant(0.01 * i);
    p.points.push_back(q);
  }
  return p;
}

}  // namespace

TEST(Plan, HermiteReproducesCubicMotion) {
  const Vec3 a(10.8, -9.6, 4.8), b(0.01, 0.02, -0.01), c(1e-3, -2e-3, 5e-4), d(-1e-5, 2e-5, 3e-5);
  const Plan p = cubicPlan(a, b, c, d, 100.0, 41);
  ASSERT_TRUE(p.valid());
  for (double t = 0.0; t <= 12.0; t += 0.0731) {
    const PlanPoint s = samplePlan(p, 100.0 + t);
    EXPECT_LT((s.r_world - (a + b * t + c * t * t + d * t * t * t)).norm(), 1e-12);
    EXPECT_LT((s.v_world - (b + 2 * c * t + 3 * d * t * t)).norm(), 1e-12);
  }
}

TEST(Plan, HoldsFinalPoseAtRestAfterTheEnd) {
  const Plan p = cubicPlan(Vec3(1, 2, 3), Vec3(0.01, 0, 0), Vec3::Zero(), Vec3::Zero(), 5.0, 5);
  const PlanPoint s = samplePlan(p, 50.0);
  EXPECT_LT((s.r_world - p.points.back().r_world).norm(), 1e-15);
  EXPECT_TRUE(s.v_world.isZero(0.0));
  EXPECT_TRUE(s.force_world.isZero(0.0));
  const PlanPoint before = samplePlan(p, 0.0);
  EXPECT_LT((before.r_world - p.points.front().r_world).norm(), 1e-15);
}

// A plan with a stop past its end (a local plan's terminal braking): position and velocity run on
// continuously from the last row, the velocity falls linearly to zero over the stop under the
// last row's force, then the plan rests where the stop ends.
TEST(Plan, PastTheEndFollowsItsStopThenRests) {
  Plan p = cubicPlan(Vec3(1, 2, 3), Vec3(0.03, -0.02, 0.01), Vec3::Zero(), Vec3::Zero(), 5.0, 5);  // ends at 6.2 s
  const double T = 4.0;
  p.stop_duration_s = T;
  const Vec3 v_end = p.points.back().v_world, r_end = p.points.back().r_world;
  p.points.back().force_world = -9.6 * v_end / T;  // m a for a = |v_end| / T along -v_end
  ASSERT_TRUE(p.valid());
  EXPECT_DOUBLE_EQ(p.restTime(), 6.2 + T);
  const PlanPoint at_end = samplePlan(p, 6.2);
  EXPECT_LT((at_end.r_world - r_end).norm(), 1e-15);
  EXPECT_LT((at_end.v_world - v_end).norm(), 1e-15);
  for (double tau = 0.0; tau < T; tau += 0.37) {
    const PlanPoint s = samplePlan(p, 6.2 + tau);
    EXPECT_LT((s.v_world - v_end * (1.0 - tau / T)).norm(), 1e-15) << tau;
    EXPECT_LT((s.force_world - p.points.back().force_world).norm(), 1e-15) << tau;
    // The position is the integral of the velocity (central difference).
    const double h = 1e-4;
    const Vec3 dr = (samplePlan(p, 6.2 + tau + h).r_world - samplePlan(p, 6.2 + tau - h).r_world) / (2 * h);
    if (tau > h) {
      EXPECT_LT((dr - s.v_world).norm(), 1e-9) << tau;
    }
  }
  const PlanPoint rest = samplePlan(p, 6.2 + T + 3.0);
  EXPECT_LT((rest.r_world - (r_end + 0.5 * T * v_end)).norm(), 1e-15);
  EXPECT_TRUE(rest.v_world.isZero(0.0));
  EXPECT_TRUE(rest.force_world.isZero(0.0));
  // The reference force averages the stop's force over the step that straddles the rest time.
  Reference ref;
  fillReference(p, 6.2 + T - 0.05, 0.2, 3, &ref);
  EXPECT_LT((ref.force_world.col(0) - 0.25 * p.points.back().force_world).norm(), 1e-15);
  EXPECT_TRUE(ref.force_world.col(1).isZero(0.0));
  EXPECT_LT((ref.x_world.col(2).head<3>() - rest.r_world).norm(), 1e-15);
  // Without a stop the last row's force is not flown: at rest at once.
  p.stop_duration_s = 0.0;
  EXPECT_TRUE(samplePlan(p, 6.3).force_world.isZero(0.0));
  EXPECT_TRUE(samplePlan(p, 6.3).v_world.isZero(0.0));
}

TEST(Plan, ReferenceForceIsTheHeldForceAveragedOverEachStep) {
  const Plan p = cubicPlan(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.0, 4);  // rows at 0, .3, .6, .9
  Reference ref;
  fillReference(p, 0.2, 0.2, 6, &ref);
  // Step [0.2, 0.4]: 0.1 s of row 0 (0 N) and 0.1 s of row 1 (0.01 N).
  EXPECT_NEAR(ref.force_world(0, 0), 0.005, 1e-15);
  // Step [0.4, 0.6]: row 1 only.
  EXPECT_NEAR(ref.force_world(1, 1), 0.01, 1e-15);
  // Step [0.8, 1.0]: 0.1 s of row 2 (0.02 N), then the plan has ended (0 N).
  EXPECT_NEAR(ref.force_world(2, 3), 0.01, 1e-15);
  EXPECT_NEAR(ref.force_world(0, 5), 0.0, 1e-15);
  EXPECT_EQ(ref.horizon, 6);
}

TEST(Plan, ValidityChecks) {
  Plan p = cubicPlan(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.0, 3);
  std::string why;
  EXPECT_TRUE(p.valid(&why));
  p.points[2].t_s = p.points[1].t_s;
  EXPECT_FALSE(p.valid(&why));
  EXPECT_NE(why.find("time"), std::string::npos);
  p = cubicPlan(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.0, 3);
  p.points[1].v_world(1) = std::nan("");
  EXPECT_FALSE(p.valid(&why));
  EXPECT_FALSE(Plan().valid(&why));
  for (double stop : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    p = cubicPlan(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.0, 3);
    p.stop_duration_s = stop;
    EXPECT_FALSE(p.valid(&why)) << stop;
    EXPECT_NE(why.find("stop duration"), std::string::npos) << why;
  }
}

// A plan from rest that arrives 2.4 s after its start: a robot still at rest at the start is
// matched by delaying the plan by that age; a robot that followed the plan needs no delay; the
// delay never exceeds the plan's age nor the bound.
TEST(Plan, AlignmentDelayMatchesTheRobotToTheLatePlan) {
  const Vec3 a(10.64, -9.17, 4.60), zero = Vec3::Zero(), c(-4e-3, 2e-3, 4e-3), d(1e-4, -5e-5, -1e-4);
  const double t0 = 61.1, age = 2.4;
  const Plan p = cubicPlan(a, zero, c, d, t0, 41);
  rattle::model::TransState at_start;
  at_start << a, zero;
  const double delay = alignmentDelay(p, t0 + age, at_start, 5.0, 1.0, 0.02);
  EXPECT_NEAR(delay, age, 0.02 + 1e-9);
  Plan shifted = p;
  delayPlan(&shifted, delay);
  EXPECT_LT((samplePlan(shifted, t0 + age).r_world - a).norm(), 1e-6);
  EXPECT_NEAR(shifted.startTime(), p.startTime() + delay, 1e-12);
  EXPECT_NEAR(shifted.endTime(), p.endTime() + delay, 1e-12);
  // Following the plan: its own state at now.
  const PlanPoint on = samplePlan(p, t0 + age);
  rattle::model::TransState following;
  following << on.r_world, on.v_world;
  EXPECT_EQ(alignmentDelay(p, t0 + age, following, 5.0, 1.0, 0.02), 0.0);
  // Bounded by max_delay and by the age; a plan starting in the future is never delayed.
  EXPECT_LE(alignmentDelay(p, t0 + age, at_start, 1.0, 1.0, 0.02), 1.0 + 1e-12);
  EXPECT_EQ(alignmentDelay(p, t0 - 1.0, at_start, 5.0, 1.0, 0.02), 0.0);
  rattle::model::TransState bad = at_start;
  bad(0) = std::nan("");
  EXPECT_EQ(alignmentDelay(p, t0 + age, bad, 5.0, 1.0, 0.02), 0.0);
}
