// Tube MPC core: settings, W and Z from the estimate, the condensed QP, and closed loops.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "rattle/model/config.h"
#include "rattle/model/rigid_body.h"
#include "rattle/model/scenario.h"
#include "rattle/tube_mpc/tube_mpc.h"

using namespace rattle::tube_mpc;
using rattle::model::TransState;
using rattle::model::Vec3;

namespace {

const std::string kConfig = std::string(RATTLE_SOURCE_DIR) + "/config/tube_mpc.yaml";
const Vec3 kBodyLimit = Vec3::Constant(0.15);

TubeMpcSettings settings() { return TubeMpcSettings::load(kConfig); }

// Writes the config with one field replaced and returns the path.
std::string withField(const std::string& section, const std::string& key, const YAML::Node& value) {
  YAML::Node root = YAML::LoadFile(kConfig);
  root[section][key] = value;
  const std::string path = "/tmp/rattle_tube_mpc_test_" + section + "_" + key + ".yaml";
  std::ofstream(path) << root;
  return path;
}

}  // namespace

TEST(Settings, LoadsProjectConfig) {
  const TubeMpcSettings s = settings();
  EXPECT_DOUBLE_EQ(s.dt_s, 0.2);
  EXPECT_EQ(s.horizon_steps, 25);
  EXPECT_DOUBLE_EQ(s.q_position, 100.0);
  EXPECT_DOUBLE_EQ(s.lqr_r_force, 0.5);
  EXPECT_DOUBLE_EQ(s.attitude_natural_frequency_radps, 0.4);
  EXPECT_DOUBLE_EQ(s.attitude_damping_ratio, 1.0);
  EXPECT_DOUBLE_EQ(s.torque_norm_max_Nm, 0.026);
  EXPECT_FALSE(s.summary().empty());
  EXPECT_NEAR(worldForceLimit(s, kBodyLimit)(0), 0.15 / std::sqrt(3.0), 1e-15);
}

// W's actuator term comes from the scenario (its simulation profile's actuator block), not from
// this config: k sqrt(max scale_sigma^2 + noise_fraction^2) F_max per world axis, and W grows by its
// one-step effect (B(m_low) f), which the closed-loop tests of W rely on.
TEST(Settings, ActuatorErrorBoundComesFromTheScenario) {
  const auto sc = rattle::model::Scenario::load(std::string(RATTLE_SOURCE_DIR) + "/config/scenarios/iss_two_walls.yaml");
  TubeMpcSettings s = settings();
  ASSERT_TRUE(s.actuator_error_in_w);
  EXPECT_EQ(s.actuator_force_bound_N, Vec3::Zero());  // no scenario yet
  s.applyScenario(sc);
  const double sigma = std::sqrt(sc.actuator.force_scale_sigma.cwiseAbs2().maxCoeff() +
                                 sc.actuator.force_noise_fraction * sc.actuator.force_noise_fraction);
  ASSERT_GT(sigma, 0.0);
  const Vec3 f_world = s.worldForceLimitForRobot();
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(s.actuator_force_bound_N(a), s.sigma_multiplier * sigma * f_world(a), 1e-15);
  TubeMpcSettings off = settings();
  off.actuator_error_in_w = false;
  off.applyScenario(sc);
  EXPECT_EQ(off.actuator_force_bound_N, Vec3::Zero());
  const TubeModel with = buildTubeModel(s, f_world, 9.5, 0.009), without = buildTubeModel(off, f_world, 9.5, 0.009);
  ASSERT_TRUE(with.ok() && without.ok());
  const double dt = s.dt_s, m_low = with.mass_low_kg;
  EXPECT_NEAR(with.axis[0].w_half(1) - without.axis[0].w_half(1), s.actuator_force_bound_N(0) / m_low * dt, 1e-12);
  EXPECT_GT(with.axis[0].tightening_N, without.axis[0].tightening_N);
  std::printf("actuator bound %.4f N per axis: Z %.4f m (%.4f without), tightening %.4f N (%.4f without) of %.4f N\n",
              s.actuator_force_bound_N(0), with.axis[0].mrpi.extent(0), without.axis[0].mrpi.extent(0),
              with.axis[0].tightening_N, without.axis[0].tightening_N, f_world(0));
}

TEST(Settings, BadValuesNameFileAndField) {
  struct Case {
    std::string section, key;
    YAML::Node value;
    std::string field;
  };
  const std::vector<Case> cases = {
      {"controller", "dt", YAML::Node(-0.2), "controller.dt"},
      {"controller", "horizon_steps", YAML::Node(500), "controller.horizon_steps"},
      {"controller", "world_force_limit", YAML::Node("sphere"), "controller.world_force_limit"},
      {"nominal_weights", "force", YAML::Node(0.0), "nominal_weights.force"},
      {"mrpi", "epsilon", YAML::Node(1.5), "mrpi.epsilon"},
      {"disturbance", "force_floor", YAML::Node(std::vector<double>{1e-3, 0.0, 1e-3}), "disturbance.force_floor"},
      {"disturbance", "on_infeasible", YAML::Node("ignore"), "disturbance.on_infeasible"},
      {"attitude_control", "torque_norm_max", YAML::Node("big"), "attitude_control.torque_norm_max"},
      {"attitude_control", "natural_frequency", YAML::Node(0.0), "attitude_control.natural_frequency"},
      {"attitude_control", "natural_frequency", YAML::Node(7.0), "attitude_control.natural_frequency"},
      {"attitude_control", "damping_ratio", YAML::Node(0.37), "attitude_control.damping_ratio"},
      {"attitude_control", "damping_ratio", YAML::Node(-1.0), "attitude_control.damping_ratio"},
  };
  for (const auto& c : cases) {
    const std::string path = withField(c.section, c.key, c.value);
    try {
      TubeMpcSettings::load(path);
      ADD_FAILURE() << "accepted bad " << c.field;
    } catch (const rattle::model::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
    std::remove(path.c_str());
  }
}

TEST(Disturbance, CoversTheMassIntervalExactly) {
  const TubeMpcSettings s = settings();
  const double m_hat = 9.6, sigma = 0.5, F = 0.0866;
  double m_low = 0.0;
  const Eigen::Vector2d w = disturbanceHalfWidths(s, 2.0, F, 0.0, m_hat, sigma, &m_low);
  EXPECT_DOUBLE_EQ(m_low, 8.6);
  // The worst one-step deviation over a fine grid of true masses and forces equals w.
  double worst_v = 0.0, worst_p = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double m = m_low + i * (4.0 * sigma) / 1000.0;
    for (double u : {-F, F}) {
      const Eigen::Vector2d d =
          (rattle::model::DoubleIntegrator::B(m, s.dt_s) - rattle::model::DoubleIntegrator::B(m_hat, s.dt_s)) * u;
      worst_p = std::max(worst_p, std::abs(d(0)));
      worst_v = std::max(worst_v, std::abs(d(1)));
    }
  }
  EXPECT_NEAR(worst_p, w(0), 1e-15);
  EXPECT_NEAR(worst_v, w(1), 1e-15);
}

TEST(TubeModel, ShrinksMonotonicallyAsSigmaDecreases) {
  const TubeMpcSettings s = settings();
  const Vec3 F = worldForceLimit(s, kBodyLimit);
  TubeModel prev;
  bool have_prev = false;
  for (double sigma : {1.0, 0.5, 0.35, 0.2, 0.1, 0.05, 0.02, 0.0}) {
    const TubeModel m = buildTubeModel(s, F, 9.583788668, sigma);
    ASSERT_EQ(m.status, TubeUpdateStatus::kOk) << sigma << ": " << m.reason;
    EXPECT_DOUBLE_EQ(m.coverage_sigma, 2.0);
    for (int a = 0; a < 3; ++a) {
      const AxisTube& t = m.axis[a];
      EXPECT_LT(t.mrpi.alpha, 1.0);
      EXPECT_NEAR(t.tightened_force_max_N + t.tightening_N, F(a), 1e-15);
      if (have_prev) {
        const AxisTube& p = prev.axis[a];
        EXPECT_LT(t.tightening_N, p.tightening_N) << sigma;
        EXPECT_LT(t.mrpi.extent(0), p.mrpi.extent(0));
        EXPECT_LT(t.mrpi.extent(1), p.mrpi.extent(1));
        EXPECT_LT(t.polygon.area(), p.polygon.area());
        // Nested: every vertex of the smaller Z lies in the larger one.
        for (const auto& v : t.polygon.vertices) EXPECT_TRUE(p.polygon.contains(v)) << sigma;
      }
    }
    prev = m;
    have_prev = true;
  }
}

TEST(TubeModel, InfeasibilityIsReportedOrCoverageReduced) {
  TubeMpcSettings s = settings();
  const Vec3 F = worldForceLimit(s, kBodyLimit);
  // The estimator prior (m 15 kg, variance 15 kg^2): +-2 sigma is too wide for the force limit.
  const TubeModel reduced = buildTubeModel(s, F, 15.0, std::sqrt(15.0));
  EXPECT_EQ(reduced.status, TubeUpdateStatus::kReducedCoverage);
  EXPECT_TRUE(reduced.ok());
  EXPECT_GT(reduced.coverage_sigma, 0.5);
  EXPECT_LT(reduced.coverage_sigma, 2.0);
  EXPECT_NE(reduced.reason.find("sigma only"), std::string::npos);
  EXPECT_GE(reduced.axis[0].tightened_force_max_N, 0.1 * F(0) * (1 - 1e-9));

  s.allow_reduced_coverage = false;
  const TubeModel rejected = buildTubeModel(s, F, 15.0, std::sqrt(15.0));
  EXPECT_EQ(rejected.status, TubeUpdateStatus::kTightenedSetEmpty);
  EXPECT_FALSE(rejected.ok());
  EXPECT_NE(rejected.reason.find("h_Z(K')"), std::string::npos) << rejected.reason;
  EXPECT_TRUE(rejected.axis[2].polygon.empty());  // no set is produced

  EXPECT_EQ(buildTubeModel(s, F, -1.0, 0.1).status, TubeUpdateStatus::kInvalidEstimate);
  EXPECT_EQ(buildTubeModel(s, F, 9.6, std::nan("")).status, TubeUpdateStatus::kInvalidEstimate);
}

// The condensed gradient and Hessian against central finite differences of the cost.
TEST(TubeModel, CondensedGradientAndHessianMatchFiniteDifferences) {
  const TubeMpcSettings s = settings();
  const TubeModel m = buildTubeModel(s, worldForceLimit(s, kBodyLimit), 9.6, 0.2);
  ASSERT_TRUE(m.ok());
  std::mt19937 rng(2);
  std::normal_distribution<double> nd(0.0, 1.0);
  const int N = m.horizon;
  for (int trial = 0; trial < 10; ++trial) {
    Reference ref = Reference::hold(Vec3::Zero(), N);
    for (int k = 0; k <= N; ++k) ref.x_world.col(k) = 0.1 * TransState::NullaryExpr([&] { return nd(rng); });
    for (int k = 0; k < N; ++k) ref.force_world.col(k) = 0.05 * Vec3::NullaryExpr([&] { return nd(rng); });
    const int axis = trial % 3;
    const Eigen::Vector2d z0(0.1 * nd(rng), 0.01 * nd(rng));
    VecN v(N), g;
    for (int k = 0; k < N; ++k) v(k) = 0.05 * nd(rng);
    axisGradient(m, axis, z0, ref, &g);
    const VecN grad = m.H * v + g;  // gradient of 0.5 v'Hv + g'v = J / 2
    const double h = 1e-6;
    for (int i = 0; i < N; ++i) {
      VecN vp = v, vm = v;
      vp(i) += h;
      vm(i) -= h;
      const double fd = (axisCost(m, axis, z0, ref, vp) - axisCost(m, axis, z0, ref, vm)) / (2 * h) / 2.0;
      EXPECT_NEAR(grad(i), fd, 1e-6 * (1.0 + std::abs(fd))) << "trial " << trial << " i " << i;
      // The cost is quadratic, so a larger step is exact up to rounding for the second derivative.
      const double h2 = 1e-3;
      for (int j = 0; j < N; j += 7) {
        VecN vpp = v, vpm = v, vmp = v, vmm = v;
        vpp(i) += h2, vpm(i) += h2, vmp(i) -= h2, vmm(i) -= h2;
        vpp(j) += h2, vpm(j) -= h2, vmp(j) += h2, vmm(j) -= h2;
        const double fd2 = (axisCost(m, axis, z0, ref, vpp) - axisCost(m, axis, z0, ref, vpm) -
                            axisCost(m, axis, z0, ref, vmp) + axisCost(m, axis, z0, ref, vmm)) /
                           (4 * h2 * h2) / 2.0;
        EXPECT_NEAR(m.H(i, j), fd2, 1e-6 * (1.0 + std::abs(fd2)));
      }
    }
  }
}

namespace {

struct LoopStats {
  int steps{0};
  double max_gauge{0.0};
  double max_unclamped_force{0.0};  // max over axes of |v + u_anc| / F_max
  double final_error{0.0};
  std::uint64_t recentres{0};
  int not_ok{0};
};

// Double integrator per axis with true mass m_true and a bounded random force inside the floor,
// controlled by the tube MPC with estimate (m_hat, sigma), moving to `goal` and holding it.
LoopStats runClosedLoop(double m_true, double m_hat, double sigma, unsigned seed, const Vec3& goal, int steps,
                        const std::vector<std::pair<int, double>>& sigma_updates = {}) {
  const TubeMpcSettings s = settings();
  const Vec3 F = worldForceLimit(s, kBodyLimit);
  TubeMpc mpc(s, F);
  EXPECT_TRUE(mpc.offerEstimate(0.0, m_hat, sigma * sigma));
  EXPECT_TRUE(mpc.hasModel());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  TransState x = TransState::Zero();
  LoopStats st;
  const Reference ref = Reference::hold(goal, s.horizon_steps);
  size_t next_update = 0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * s.dt_s;
    if (next_update < sigma_updates.size() && sigma_updates[next_update].first == k) {
      const double sg = sigma_updates[next_update++].second;
      mpc.offerEstimate(t, m_hat, sg * sg);
    }
    const StepResult r = mpc.step(t, x, ref);
    if (r.status != StepStatus::kOk) ++st.not_ok;
    for (int a = 0; a < 3; ++a) {
      const AxisTube& tube = mpc.model().axis[a];
      const Eigen::Vector2d e(x(a) - r.z0_world(a), x(a + 3) - r.z0_world(a + 3));
      st.max_gauge = std::max(st.max_gauge, tube.polygon.gauge(e));
      st.max_unclamped_force = std::max(st.max_unclamped_force, std::abs(r.v_world(a) + r.u_anc_world(a)) / F(a));
    }
    Vec3 noise;
    for (int a = 0; a < 3; ++a) noise(a) = s.force_floor_N(a) * (uni(rng) > 0.0 ? 1.0 : uni(rng));
    x = rattle::model::DoubleIntegrator::step(x, r.force_world + noise, m_true, s.dt_s);
    ++st.steps;
  }
  st.final_error = (x.head<3>() - goal).norm();
  st.recentres = mpc.recentreCount();
  return st;
}

}  // namespace

// The tube guarantee: with the true mass inside m_hat +- 2 sigma and the noise inside the floor,
// x - z never leaves Z and the commanded force never exceeds the limit (before any clamp).
TEST(ClosedLoop, ErrorStaysInTubeAndInputWithinLimits) {
  const double m_hat = 9.583788668, sigma = 0.5;
  int runs = 0;
  for (double m_true : {m_hat - 2 * sigma, m_hat - sigma, m_hat, m_hat + 2 * sigma}) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const LoopStats st = runClosedLoop(m_true, m_hat, sigma, seed, Vec3(0.3, -0.2, 0.1), 400);
      EXPECT_EQ(st.recentres, 0u) << "m_true " << m_true << " seed " << seed;
      EXPECT_LE(st.max_gauge, 1.0 + 1e-9) << "m_true " << m_true;
      EXPECT_LE(st.max_unclamped_force, 1.0 + 1e-12);
      EXPECT_GT(st.max_unclamped_force, 0.5);  // the move does use the force range
      EXPECT_EQ(st.not_ok, 0);
      EXPECT_LT(st.final_error, 0.01);
      ++runs;
    }
  }
  EXPECT_EQ(runs, 20);
}

// A true mass outside the covered interval drives the error out of Z: the check can fail, and the
// controller re-centres the nominal state (counted) instead of losing the initial-condition constraint.
TEST(ClosedLoop, MassOutsideCoverageLeavesTubeAndIsCounted) {
  const LoopStats st = runClosedLoop(4.0, 9.583788668, 0.05, 3, Vec3(0.3, -0.2, 0.1), 200);
  EXPECT_GT(st.recentres, 0u);
  EXPECT_LE(st.max_unclamped_force, 1.0 + 1e-12);
}

// Estimates arriving at the tube's update rate: the tube shrinks, the inputs stay within limits.
TEST(ClosedLoop, OnlineShrinkingTubeKeepsLimits) {
  const double m_hat = 9.583788668;
  const LoopStats st = runClosedLoop(m_hat + 0.04, m_hat, 0.5, 9, Vec3(-0.3, 0.2, 0.0), 300,
                                     {{50, 0.3}, {52, 0.25}, {100, 0.1}, {150, 0.05}});
  EXPECT_LE(st.max_unclamped_force, 1.0 + 1e-12);
  EXPECT_EQ(st.not_ok, 0);
  EXPECT_LT(st.final_error, 0.01);
}

TEST(TubeMpcController, RateLimitsEstimatesAndRejectsBadInput) {
  const TubeMpcSettings s = settings();
  TubeMpc mpc(s, worldForceLimit(s, kBodyLimit));
  const Reference ref = Reference::hold(Vec3::Zero(), s.horizon_steps);
  EXPECT_EQ(mpc.step(0.0, TransState::Zero(), ref).status, StepStatus::kNoModel);
  EXPECT_TRUE(mpc.offerEstimate(0.0, 9.6, 0.25));
  EXPECT_FALSE(mpc.offerEstimate(0.5, 9.6, 0.01));  // deferred: min_update_period 1 s
  EXPECT_TRUE(mpc.pendingEstimate());
  EXPECT_EQ(mpc.tubeUpdates(), 1u);
  mpc.step(0.6, TransState::Zero(), ref);
  EXPECT_EQ(mpc.tubeUpdates(), 1u);
  mpc.step(1.0, TransState::Zero(), ref);  // due: applied inside step
  EXPECT_EQ(mpc.tubeUpdates(), 2u);
  EXPECT_NEAR(mpc.model().mass_sigma_kg, 0.1, 1e-15);

  // A rejected estimate keeps the previous tube and says why.
  EXPECT_EQ(mpc.applyEstimate(3.0, -2.0, 0.1), TubeUpdateStatus::kInvalidEstimate);
  EXPECT_TRUE(mpc.hasModel());
  EXPECT_NEAR(mpc.model().mass_hat_kg, 9.6, 1e-15);
  EXPECT_FALSE(mpc.lastUpdateReason().empty());

  TransState bad = TransState::Zero();
  bad(2) = std::nan("");
  const StepResult r = mpc.step(4.0, bad, ref);
  EXPECT_EQ(r.status, StepStatus::kInvalidState);
  EXPECT_TRUE(r.force_world.isZero(0.0));
  Reference short_ref = Reference::hold(Vec3::Zero(), 10);
  EXPECT_EQ(mpc.step(4.2, TransState::Zero(), short_ref).status, StepStatus::kInvalidReference);
}
