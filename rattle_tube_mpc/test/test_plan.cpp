// Plan resampling.
#include <gtest/gtest.h>

#include <cmath>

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
