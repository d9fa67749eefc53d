// The layer-limit derivation of limits.h against values worked out by hand.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "rattle/model/limits.h"

using namespace rattle::model;

TEST(Limits, InscribedWorldBoxIsSmallestBodyLimitOverRootThree) {
  // 0.15 / sqrt(3) = 0.0866025...
  const Vec3 w = inscribedWorldForceBox(Vec3::Constant(0.15));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(w(i), 0.0866025403784, 1e-12);
  // The smallest axis sets every world axis: 0.41 / sqrt(3) = 0.236714...
  const Vec3 h = inscribedWorldForceBox(Vec3(0.85, 0.41, 0.41));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(h(i), 0.2367135, 1e-6);
  EXPECT_THROW(inscribedWorldForceBox(Vec3(0.15, 0.0, 0.15)), std::invalid_argument);
  EXPECT_THROW(inscribedWorldForceBox(Vec3(0.15, std::nan(""), 0.15)), std::invalid_argument);
}

TEST(Limits, InscribedWorldBoxCornerFitsTheBodyBoxAtWorstAttitude) {
  // The world box corner (0.0866, 0.0866, 0.0866) has norm 0.15: rotated onto a body axis it meets
  // the 0.15 N limit exactly, and never exceeds it.
  const Vec3 body(0.15, 0.15, 0.15);
  const Vec3 w = inscribedWorldForceBox(body);
  const Vec3 corner = w;
  const Eigen::Quaterniond onto_x = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitX(), corner);  // body x -> corner
  EXPECT_NEAR((onto_x.conjugate() * corner)(0), 0.15, 1e-12);
  EXPECT_TRUE(forceWithinLimits(corner, onto_x, w, body, 1e-12));
  EXPECT_FALSE(forceWithinLimits(1.01 * corner, onto_x, 1.01 * w, body, 0.0));
}

TEST(Limits, BallRadiusIsSmallestAxis) {
  EXPECT_DOUBLE_EQ(forceBallRadius(Vec3(0.07, 0.065, 0.08)), 0.065);
}

TEST(Limits, PrimitiveMagnitudeLeavesRoomForMassUncertaintyAndFraction) {
  // 0.8 * 0.07 * 9.6 / (9.6 + 2 * 0.2) = 0.8 * 0.07 * 0.96 = 0.05376 N.
  EXPECT_NEAR(primitiveForceMagnitude(Vec3(0.07, 0.072, 0.075), 9.6, 0.2, 2.0, 0.8), 0.05376, 1e-12);
  // Converged estimate (sigma 0): only the fraction remains.
  EXPECT_NEAR(primitiveForceMagnitude(Vec3::Constant(0.07), 9.6, 0.0, 2.0, 1.0), 0.07, 1e-15);
  // The true mass at m_hat + k sigma needs exactly the executable limit times the fraction.
  const double f = primitiveForceMagnitude(Vec3::Constant(0.07), 9.6, 0.2, 2.0, 1.0);
  EXPECT_NEAR(f / 9.6 * (9.6 + 0.4), 0.07, 1e-15);
  EXPECT_THROW(primitiveForceMagnitude(Vec3::Constant(0.07), 9.6, 0.2, 2.0, 0.0), std::invalid_argument);
  EXPECT_THROW(primitiveForceMagnitude(Vec3::Constant(0.07), 9.6, 0.2, 2.0, 1.5), std::invalid_argument);
  EXPECT_THROW(primitiveForceMagnitude(Vec3::Constant(0.07), -1.0, 0.2, 2.0, 0.5), std::invalid_argument);
  EXPECT_THROW(primitiveForceMagnitude(Vec3(0.07, -0.1, 0.07), 9.6, 0.2, 2.0, 0.5), std::invalid_argument);
}

TEST(Limits, ForceWithinLimitsChecksWorldAndBodyAxes) {
  const Vec3 world(0.07, 0.07, 0.07), body(0.15, 0.15, 0.15);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(M_PI / 4.0, Vec3::UnitZ()));
  // World (0.07, 0.07, 0) under a 45 deg yaw is body (0.099, 0, 0): inside both boxes.
  EXPECT_TRUE(forceWithinLimits(Vec3(0.07, 0.07, 0.0), q, world, body));
  EXPECT_FALSE(forceWithinLimits(Vec3(0.071, 0.0, 0.0), q, world, body));
  // Body limit binding: a 0.1 N body-x limit against 0.099 N is inside, 0.098 N outside.
  EXPECT_TRUE(forceWithinLimits(Vec3(0.07, 0.07, 0.0), q, world, Vec3(0.1, 0.15, 0.15)));
  EXPECT_FALSE(forceWithinLimits(Vec3(0.07, 0.07, 0.0), q, world, Vec3(0.098, 0.15, 0.15)));
}

TEST(Limits, TubeReportIsUsableOnlyWhenCertifiedAndInRange) {
  rattle::model::TubeReport r;
  EXPECT_EQ(r.problem(), "no certified tube");
  r.certified = true;
  r.executable_force_world_N = rattle::model::Vec3::Constant(0.084);
  r.z_extent_world_m = rattle::model::Vec3::Constant(0.001);
  r.mass_hat_kg = 9.6;
  r.mass_sigma_kg = 0.07;
  r.coverage_sigma = 2.0;
  EXPECT_EQ(r.problem(), "");
  // The primitive is the same derivation as primitiveForceMagnitude of the report's values.
  EXPECT_DOUBLE_EQ(rattle::model::primitiveForce(r, 1.0), 0.084 * 9.6 / (9.6 + 2.0 * 0.07));
  rattle::model::TubeReport bad = r;
  bad.executable_force_world_N(1) = 0.0;
  EXPECT_NE(bad.problem().find("force"), std::string::npos);
  bad = r;
  bad.z_extent_world_m(2) = std::nan("");
  EXPECT_NE(bad.problem().find("extents"), std::string::npos);
  bad = r;
  bad.mass_sigma_kg = -1.0;
  EXPECT_NE(bad.problem().find("mass"), std::string::npos);
}
