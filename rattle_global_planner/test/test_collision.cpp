// Bullet clearance and the motion checker against the exact clearance of rattle_model.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "rattle/global_planner/collision.h"
#include "rattle/model/world.h"

using namespace rattle;
using namespace rattle::global_planner;

namespace {

model::Ellipsoid makeEllipsoid(const Vec3& c, const Vec3& axes, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  model::Ellipsoid e;
  e.id = "e";
  e.center_world = c;
  e.semi_axes = axes;
  e.world_R_ellipsoid = q;
  return e;
}

MotionChecker::Limits wideLimits() {
  MotionChecker::Limits l;
  l.bounds.min = Vec3::Constant(-10.0);
  l.bounds.max = Vec3::Constant(10.0);
  l.velocity_max_world = Vec3::Constant(0.2);
  l.clearance_margin_m = 0.01;
  l.certification_resolution_m = 1e-3;
  l.bullet_tolerance_m = 5e-4;
  return l;
}

}  // namespace

// Random ellipsoids (axes 0.03 - 2 m, random attitude, centres far from the origin as in the ISS
// frame) and points from inside to 1 m outside: Bullet reports every overlap, its clearance when
// apart never exceeds the exact one and is within 1 mm of it, and the cheap bound never exceeds it.
TEST(BulletClearance, CertifiedAndTightAgainstExactClearance) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), ax(0.03, 2.0), off(-0.5, 1.0);
  BulletClearance bc;
  double max_err = 0.0;
  int cheap_violations = 0, bullet_violations = 0, separated = 0;
  const double radius = 0.15;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    const model::Ellipsoid e = makeEllipsoid(Vec3(10.8, -8.5, 4.9) + 0.3 * Vec3(u(rng), u(rng), u(rng)),
                                             Vec3(ax(rng), ax(rng), ax(rng)), q);
    bc.setObstacles({e}, radius);
    for (int k = 0; k < 20; ++k) {
      // A point at signed distance about `off` from the surface along a random direction.
      Vec3 closest;
      const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
      const Vec3 on = e.center_world + e.world_R_ellipsoid * (e.semi_axes.cwiseProduct(dir.normalized()));
      const Vec3 p = on + off(rng) * (e.world_R_ellipsoid * dir);
      const double exact = model::sphereClearance(e, p, radius);
      const double bullet = bc.clearance(0, p);
      if (bullet > 0.0) {
        ++separated;
        max_err = std::max(max_err, exact - bullet);
        if (bullet > exact + 1e-12) ++bullet_violations;
      }
      if (exact < 0.0) {
        EXPECT_LT(bullet, 0.0) << "overlap not reported at " << p.transpose();
      }
      if (bc.cheapLowerBound(0, p) > exact + 1e-12) ++cheap_violations;
    }
  }
  // Conservative by at most 2 mm over these 6000 points. Measured: 1.034 mm with Debian 12's
  // aarch64 Bullet under qemu (its single-precision GJK stops at a slightly different separating
  // direction there), 0.497 mm on x86-64. The bound is tightness only: never optimistic is
  // bullet_violations == 0 below.
  EXPECT_LT(max_err, 2e-3);
  EXPECT_EQ(bullet_violations, 0);
  EXPECT_EQ(cheap_violations, 0);
  EXPECT_GT(separated, 1000);
  RecordProperty("max_bullet_error_m", std::to_string(max_err));
}

// Touching, inside and near-miss states around the ISS wall, decided like the exact clearance.
TEST(MotionChecker, TouchingInsideNearMiss) {
  const model::Ellipsoid wall = makeEllipsoid(Vec3(10.3, -8.5, 4.9), Vec3(0.5, 0.05, 2.0));
  MotionChecker mc;
  MotionChecker::Limits lim = wideLimits();
  lim.bounds.min = Vec3(0.0, -20.0, 0.0);
  lim.bounds.max = Vec3(20.0, 0.0, 20.0);
  mc.setLimits(lim);
  mc.setObstacles({wall}, 0.15);
  // wall_1 of the ISS scenarios; bounds wide enough to contain it
  auto at = [&](double clearance_m) {
    // Along +y from the wall's face at x = 10.3, z = 4.9 the surface is at y = -8.45.
    TransState x;
    x << 10.3, -8.45 + 0.15 + clearance_m, 4.9, 0.0, 0.0, 0.0;
    EXPECT_NEAR(model::sphereClearance(wall, x.head<3>(), 0.15), clearance_m, 1e-9);
    return mc.checkState(x);
  };
  EXPECT_EQ(at(0.0), MotionCheck::kCollision);     // touching
  EXPECT_EQ(at(-0.1), MotionCheck::kCollision);    // sphere overlaps the wall
  EXPECT_EQ(at(-0.2), MotionCheck::kCollision);    // centre on the wall's mid-plane
  EXPECT_EQ(at(0.005), MotionCheck::kCollision);   // clear, but inside the margin
  const double just_enough = lim.clearance_margin_m + lim.certification_resolution_m + lim.bullet_tolerance_m + 1e-4;
  EXPECT_EQ(at(just_enough), MotionCheck::kValid); // near miss outside the margin
  EXPECT_EQ(at(0.5), MotionCheck::kValid);
}

// The flight code checks only the ends of a motion; this one is free at both ends and crosses the wall.
TEST(MotionChecker, RejectsMotionThroughObstacleWithFreeEnds) {
  const model::Ellipsoid wall = makeEllipsoid(Vec3(0.0, 0.0, 0.0), Vec3(0.5, 0.05, 2.0));
  MotionChecker mc;
  mc.setLimits(wideLimits());
  mc.setObstacles({wall}, 0.15);
  TransState x0;
  x0 << 0.0, -0.4, 0.0, 0.0, 0.2, 0.0;  // crosses y = 0 at 0.2 m/s, ends at y = +0.4 after 4 s
  EXPECT_EQ(mc.checkState(x0), MotionCheck::kValid);
  TransState x1 = x0;
  x1(1) = 0.4;
  EXPECT_EQ(mc.checkState(x1), MotionCheck::kValid);
  EXPECT_EQ(mc.checkMotion(x0, Vec3::Zero(), 4.0), MotionCheck::kCollision);
  // Passing beside the wall's end (z = 2.0 + 0.15 + 0.03) is valid.
  x0(2) = 2.18;
  EXPECT_EQ(mc.checkMotion(x0, Vec3::Zero(), 4.0), MotionCheck::kValid);
}

TEST(MotionChecker, BoundsAndVelocityAnalytic) {
  MotionChecker mc;
  MotionChecker::Limits lim = wideLimits();
  lim.bounds.min = Vec3::Zero();
  lim.bounds.max = Vec3::Ones();
  lim.velocity_max_world = Vec3::Constant(0.05);
  mc.setLimits(lim);
  mc.setObstacles({}, 0.15);
  // Moves towards x = 1, overshoots to x = 1.0625 at t = 5 s, and returns inside by t = 10 s.
  TransState x0;
  x0 << 0.9, 0.5, 0.5, 0.05, 0.0, 0.0;
  const Vec3 a(-0.01, 0.0, 0.0);
  EXPECT_TRUE(lim.bounds.contains((x0.head<3>() + x0.tail<3>() * 10.0 + 0.5 * a * 100.0)));
  EXPECT_EQ(mc.checkMotion(x0, a, 10.0), MotionCheck::kOutOfBounds);
  EXPECT_EQ(mc.checkMotion(x0, a, 1.0), MotionCheck::kValid);
  EXPECT_EQ(mc.checkMotion(x0, Vec3(0.001, 0.0, 0.0), 1.0), MotionCheck::kVelocityLimit);
  TransState bad = x0;
  bad(3) = std::nan("");
  EXPECT_EQ(mc.checkMotion(bad, a, 1.0), MotionCheck::kNotFinite);
  EXPECT_EQ(mc.checkState(bad), MotionCheck::kNotFinite);
}

// Soundness, statistically: random worlds and motions; every motion declared valid keeps at least
// the margin of exact clearance at 1 mm spacing.
TEST(MotionChecker, ValidMotionsAreCollisionFreeAtOneMillimetre) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), ax(0.05, 0.6);
  const MotionChecker::Limits lim = wideLimits();
  int valid = 0, rejected = 0, violations = 0;
  for (int w = 0; w < 12; ++w) {
    std::vector<model::Ellipsoid> obs;
    for (int k = 0; k < 4; ++k) {
      obs.push_back(makeEllipsoid(Vec3(u(rng), u(rng), u(rng)), Vec3(ax(rng), ax(rng), ax(rng)),
                                  Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized()));
    }
    MotionChecker mc;
    mc.setLimits(lim);
    mc.setObstacles(obs, 0.15);
    model::World world;
    world.obstacles = obs;
    world.robot_radius = 0.15;
    for (int m = 0; m < 100; ++m) {
      TransState x0;
      x0 << 1.5 * Vec3(u(rng), u(rng), u(rng)), 0.1 * Vec3(u(rng), u(rng), u(rng));
      const Vec3 a = 0.02 * Vec3(u(rng), u(rng), u(rng));
      const double T = 4.0;
      if (mc.checkMotion(x0, a, T) != MotionCheck::kValid) {
        ++rejected;
        continue;
      }
      ++valid;
      // speed <= v_bar on the motion, so samples v_bar T / n apart are at most 1 mm apart
      const double v_bar = std::max(x0.tail<3>().norm(), (x0.tail<3>() + a * T).norm());
      const int n = std::max(1, static_cast<int>(std::ceil(v_bar * T / 1e-3)));
      for (int k = 0; k <= n; ++k) {
        const double t = T * k / n;
        const Vec3 p = x0.head<3>() + x0.tail<3>() * t + 0.5 * a * t * t;
        if (world.clearance(p) < lim.clearance_margin_m) ++violations;
      }
    }
  }
  EXPECT_EQ(violations, 0);
  EXPECT_GT(valid, 100);    // the test exercises both outcomes
  EXPECT_GT(rejected, 100);
}
