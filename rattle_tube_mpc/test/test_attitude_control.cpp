// Attitude control: plan torque feedforward + critically damped feedback scaled by the inertia
// estimate. Flown on the 6-DOF rigid body of rattle_model with Astrobee's true inertia.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "rattle/model/rigid_body.h"
#include "rattle/model/scenario.h"
#include "rattle/tube_mpc/attitude_control.h"
#include "rattle/tube_mpc/settings.h"

using namespace rattle::tube_mpc;
using rattle::model::Input;
using rattle::model::State;
using rattle::model::Theta;
using rattle::model::Vec3;
namespace model = rattle::model;

namespace {

const std::string kRoot = RATTLE_SOURCE_DIR;

const model::RobotDescription& robot() {
  static const model::RobotDescription r = model::RobotDescription::load(kRoot + "/config/astrobee.yaml");
  return r;
}
AttitudeControlGains configGains() { return attitudeGains(TubeMpcSettings::load(kRoot + "/config/tube_mpc.yaml")); }

Theta thetaWith(const Vec3& inertia_diag) { return (Theta() << robot().params.mass, inertia_diag).finished(); }

Eigen::Quaterniond smallRotation(const Vec3& rotvec) {
  const double a = rotvec.norm();
  if (a < 1e-15) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, rotvec / a));
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0.0, mb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// The local planner's plan: nodes every 0.3 s, torque held from one node to the next, states from
// the rigid-body model with the planner's inertia (the current estimate).
constexpr double kPlanDt = 0.3;
constexpr int kPlanSteps = 40;  // one local plan: 12 s
constexpr double kControlDt = 1.0 / 62.5;

struct PlannedExcitation {
  std::vector<State> x;         ///< nodes k = 0..K
  std::vector<Vec3> tau_body;   ///< held over [k dt, (k + 1) dt), k = 0..K-1
  Theta theta_plan;             ///< model the plan was made with
  double duration() const { return kPlanDt * static_cast<double>(tau_body.size()); }
  /// The planned state at t (exact for the plan's model: fine RK4 from the node before t).
  State stateAt(double t) const {
    const int k = std::min(static_cast<int>(std::floor(t / kPlanDt)), static_cast<int>(tau_body.size()) - 1);
    const double dt = t - kPlanDt * k;
    if (dt <= 0.0) return x[static_cast<size_t>(k)];
    Input u;
    u << Vec3::Zero(), tau_body[static_cast<size_t>(k)];
    return model::rk4Integrate(x[static_cast<size_t>(k)], u, theta_plan, dt, std::max(1, static_cast<int>(std::ceil(dt / 0.004))));
  }
  Vec3 torqueAt(double t) const {
    const int k = std::min(static_cast<int>(std::floor(t / kPlanDt)), static_cast<int>(tau_body.size()) - 1);
    return tau_body[static_cast<size_t>(k)];
  }
};

// Torque sinusoids like the local planner's cold-start excitation: per axis period period_s(i),
// phase phase(i), amplitude amp(i), under the planner's half-sine envelope over each 12 s plan
// (so that each plan starts and ends near rest), `plans` plans in a row.
PlannedExcitation makeExcitation(const Vec3& inertia_plan, const Vec3& period_s, const Vec3& phase, const Vec3& amp,
                                 int plans) {
  PlannedExcitation p;
  p.theta_plan = thetaWith(inertia_plan);
  p.x.push_back(model::makeState(Vec3::Zero(), Vec3::Zero(), Eigen::Quaterniond::Identity(), Vec3::Zero()));
  for (int k = 0; k < plans * kPlanSteps; ++k) {
    const double env = std::sin(M_PI * ((k % kPlanSteps) + 0.5) / kPlanSteps);
    Vec3 tau;
    for (int i = 0; i < 3; ++i) {
      tau(i) = env * amp(i) * std::sin(2.0 * M_PI * (k + 0.5) * kPlanDt / period_s(i) + phase(i));
    }
    p.tau_body.push_back(tau);
    Input u;
    u << Vec3::Zero(), tau;
    p.x.push_back(model::rk4Integrate(p.x.back(), u, p.theta_plan, kPlanDt, 75));
  }
  return p;
}

struct FlightNoise {
  double gyro_sigma{1e-3};         ///< rad/s, white
  double attitude_sigma{1e-3};     ///< rad per axis, white
  double torque_sigma{1e-5};       ///< N m per axis: a constant bias of this size plus white noise
};

struct FlightResult {
  Vec3 correlation{Vec3::Zero()};  ///< Pearson(applied, planned) per body axis
  Vec3 torque_deviation{Vec3::Zero()};  ///< RMS(applied - planned) / RMS(planned) per body axis
  double attitude_rms_rad{0.0}, rate_rms_radps{0.0};
  double attitude_max_rad{0.0};
  double planned_rate_rms_radps{0.0};
  double hold_attitude_rms_rad{0.0};  ///< over the last 30 s of holding the final pose (60 s) after the plan
  int saturated_ticks{0}, ticks{0};
};

using Controller = std::function<AttitudeCommand(const Eigen::Quaterniond& q_world_body, const Vec3& omega_body,
                                                 const AttitudeReference& ref)>;

// Flies the plan at 62.5 Hz on the plant with the true inertia (zero-order hold of the command),
// measured attitude and rate noisy, with a disturbance torque; then holds the final planned pose
// for `hold_s`.
FlightResult fly(const PlannedExcitation& plan, const Controller& control, const FlightNoise& noise, unsigned seed,
                 double hold_s = 60.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  auto gauss3 = [&](double s) { return Vec3(s * nd(rng), s * nd(rng), s * nd(rng)); };
  const Vec3 torque_bias = gauss3(noise.torque_sigma);
  const Theta theta_true = robot().params.theta();
  State x = plan.x.front();
  std::vector<double> applied[3], planned[3];
  FlightResult r;
  double se2 = 0.0, sw2 = 0.0, swr2 = 0.0, sh2 = 0.0;
  int n_plan = 0, n_hold = 0;
  const State x_end = plan.x.back();
  const int ticks = static_cast<int>(std::floor((plan.duration() + hold_s) / kControlDt));
  for (int j = 0; j < ticks; ++j) {
    const double t = j * kControlDt;
    const bool on_plan = t < plan.duration();
    AttitudeReference ref;
    if (on_plan) {
      const State xr = plan.stateAt(t);
      ref.q_world_body = model::quatFromState(xr);
      ref.omega_body = xr.segment<3>(model::kOmega);
      ref.tau_body = plan.torqueAt(t);
    } else {  // the plan has ended: hold its final pose at rest
      ref.q_world_body = model::quatFromState(x_end);
    }
    const Eigen::Quaterniond q_true = model::quatFromState(x);
    const Vec3 omega_true = x.segment<3>(model::kOmega);
    const Eigen::Quaterniond q_meas = q_true * smallRotation(gauss3(noise.attitude_sigma));
    const Vec3 omega_meas = omega_true + gauss3(noise.gyro_sigma);
    const AttitudeCommand cmd = control(q_meas, omega_meas, ref);
    if (cmd.saturated) ++r.saturated_ticks;

    const Vec3 e = attitudeError(q_true, ref.q_world_body);
    const Vec3 we = omega_true - (q_true.conjugate() * ref.q_world_body) * ref.omega_body;
    if (on_plan) {
      for (int i = 0; i < 3; ++i) {
        applied[i].push_back(cmd.tau_body(i));
        planned[i].push_back(ref.tau_body(i));
      }
      se2 += e.squaredNorm();
      sw2 += we.squaredNorm();
      swr2 += ref.omega_body.squaredNorm();
      r.attitude_max_rad = std::max(r.attitude_max_rad, e.norm());
      ++n_plan;
    } else if (t >= plan.duration() + hold_s - 30.0) {
      sh2 += e.squaredNorm();
      ++n_hold;
    }
    Input u;
    u << Vec3::Zero(), cmd.tau_body + torque_bias + gauss3(noise.torque_sigma);
    x = model::rk4Integrate(x, u, theta_true, kControlDt, 1);
  }
  for (int i = 0; i < 3; ++i) {
    r.correlation(i) = pearson(applied[i], planned[i]);
    double sd = 0.0, sp = 0.0;
    for (size_t k = 0; k < applied[i].size(); ++k) {
      sd += (applied[i][k] - planned[i][k]) * (applied[i][k] - planned[i][k]);
      sp += planned[i][k] * planned[i][k];
    }
    r.torque_deviation(i) = std::sqrt(sd / sp);
  }
  r.attitude_rms_rad = std::sqrt(se2 / n_plan);
  r.rate_rms_radps = std::sqrt(sw2 / n_plan);
  r.planned_rate_rms_radps = std::sqrt(swr2 / n_plan);
  r.hold_attitude_rms_rad = n_hold > 0 ? std::sqrt(sh2 / n_hold) : 0.0;
  r.ticks = n_plan;
  return r;
}

Controller controllerWith(const AttitudeControlGains& g, const Vec3& inertia_hat) {
  return [g, inertia_hat](const Eigen::Quaterniond& q, const Vec3& w, const AttitudeReference& ref) {
    return attitudeControl(g, q, w, ref, inertia_hat, robot().planning_torque_max);
  };
}

// RMS over the plan of the rotation angle of the planned attitude from its mean (about the start).
double plannedAttitudeRms(const PlannedExcitation& p) {
  double s = 0.0;
  int n = 0;
  for (double t = 0.0; t < p.duration(); t += kControlDt, ++n) {
    s += attitudeError(model::quatFromState(p.stateAt(t)), Eigen::Quaterniond::Identity()).squaredNorm();
  }
  return std::sqrt(s / n);
}

}  // namespace

TEST(AttitudeControl, ErrorIsRotationVectorOnTheShortestPath) {
  const Eigen::Quaterniond q_ref(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitZ()));
  const Vec3 axis = Vec3(1, 2, -0.5).normalized();
  const double angle = 1e-3;
  const Eigen::Quaterniond q = q_ref * Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
  EXPECT_LT((attitudeError(q, q_ref) - angle * axis).norm(), 1e-9);
  // q and -q are the same attitude.
  Eigen::Quaterniond qn(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_LT((attitudeError(qn, q_ref) - attitudeError(q, q_ref)).norm(), 1e-15);
  // 350 deg about z is a -10 deg error.
  const Eigen::Quaterniond q350 = q_ref * Eigen::Quaterniond(Eigen::AngleAxisd(350.0 * M_PI / 180, Vec3::UnitZ()));
  EXPECT_LT(attitudeError(q350, q_ref).z(), 0.0);
}

TEST(AttitudeControl, SettingsFromConfig) {
  const TubeMpcSettings s = TubeMpcSettings::load(kRoot + "/config/tube_mpc.yaml");
  const AttitudeControlGains g = attitudeGains(s);
  EXPECT_EQ(g.natural_frequency_radps, s.attitude_natural_frequency_radps);
  EXPECT_EQ(g.damping_ratio, s.attitude_damping_ratio);
  EXPECT_EQ(g.torque_norm_max_Nm, s.torque_norm_max_Nm);
  // The norm cap never cuts a torque inside the robot's planning box (its diagonal).
  EXPECT_GE(g.torque_norm_max_Nm, robot().planning_torque_max.norm());
}

// With the inertia estimate equal to the truth and a plan made with it, the rate error obeys
// d/dt omega_e = -wn^2 e - 2 zeta wn omega_e exactly, at any attitude error and rate: checked by
// central differences of the plant (controller torque held) and of the plan (its torque held).
TEST(AttitudeControl, RateErrorDynamicsAreExactlyLinear) {
  const AttitudeControlGains g = configGains();
  const Vec3 J = robot().params.inertia_diag;
  const Theta th = thetaWith(J);
  const Vec3 no_limit = Vec3::Constant(1e3);
  AttitudeControlGains g_uncapped = g;
  g_uncapped.torque_norm_max_Nm = 1e3;
  std::mt19937 rng(11);
  std::normal_distribution<double> nd(0.0, 1.0);
  auto rnd3 = [&](double s) { return Vec3(s * nd(rng), s * nd(rng), s * nd(rng)); };
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Quaterniond q_ref = smallRotation(rnd3(1.0));
    const Eigen::Quaterniond q = q_ref * smallRotation(rnd3(0.3));
    const Vec3 omega_ref = rnd3(0.1), omega = rnd3(0.1);
    AttitudeReference ref;
    ref.q_world_body = q_ref;
    ref.omega_body = omega_ref;
    ref.tau_body = rnd3(0.01);
    const AttitudeCommand cmd = attitudeControl(g_uncapped, q, omega, ref, J, no_limit);
    ASSERT_FALSE(cmd.saturated);
    Input u_body, u_ref;
    u_body << Vec3::Zero(), cmd.tau_body;
    u_ref << Vec3::Zero(), ref.tau_body;
    const State xb = model::makeState(Vec3::Zero(), Vec3::Zero(), q, omega);
    const State xr = model::makeState(Vec3::Zero(), Vec3::Zero(), q_ref, omega_ref);
    auto omegaErrAt = [&](double h) {
      const State b = model::rk4Step(xb, u_body, th, h), r = model::rk4Step(xr, u_ref, th, h);
      const Eigen::Quaterniond qb = model::quatFromState(b).normalized(), qr = model::quatFromState(r).normalized();
      return Vec3(b.segment<3>(model::kOmega) - (qb.conjugate() * qr) * r.segment<3>(model::kOmega));
    };
    const double h = 1e-4;
    const Vec3 d_omega_err = (omegaErrAt(h) - omegaErrAt(-h)) / (2.0 * h);
    const Vec3 e = attitudeError(q, q_ref);
    const Vec3 omega_err = omega - (q.conjugate() * q_ref) * omega_ref;
    const double wn = g.natural_frequency_radps, z = g.damping_ratio;
    const Vec3 expected = -wn * wn * e - 2.0 * z * wn * omega_err;
    EXPECT_LT((d_omega_err - expected).norm(), 1e-8 * (1.0 + expected.norm())) << trial;
  }
}

// (c) Caps: the norm is scaled first (direction kept), then each axis is clipped.
TEST(AttitudeControl, NormCapThenPerAxisClip) {
  AttitudeControlGains g;
  g.natural_frequency_radps = 0.4;
  g.damping_ratio = 1.0;
  g.torque_norm_max_Nm = 0.02;
  const Vec3 J = robot().params.inertia_diag;
  const Eigen::Quaterniond I = Eigen::Quaterniond::Identity();
  const Vec3 wide = Vec3::Constant(1.0);

  // Unsaturated, reference at rest (omega_ref = 0): the law is
  // J (R_e' J^-1 tau_ff - wn^2 e - 2 zeta wn omega) + omega x J omega.
  AttitudeReference ref;
  ref.tau_body = Vec3(1e-3, -2e-3, 5e-4);
  const Vec3 e0(0.01, -0.02, 0.005), w0(0.01, 0.0, -0.02);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(e0.norm(), e0.normalized()));
  const AttitudeCommand small = attitudeControl(g, q, w0, ref, J, wide);
  EXPECT_FALSE(small.saturated);
  const Vec3 e = attitudeError(q, I);
  const Vec3 alpha_ff_body = q.conjugate() * Vec3(ref.tau_body.cwiseQuotient(J));
  const Vec3 expected = J.cwiseProduct(alpha_ff_body - 0.16 * e - 0.8 * w0) + w0.cross(J.cwiseProduct(w0));
  EXPECT_LT((small.tau_body - expected).norm(), 1e-15);

  // Norm cap only: a large error, wide per-axis limits.
  ref.tau_body = Vec3(0.02, 0.01, -0.01);
  const Eigen::Quaterniond q_big(Eigen::AngleAxisd(1.5, Vec3(0.2, 1.0, 0.3).normalized()));
  const AttitudeCommand raw = attitudeControl([&] {
    AttitudeControlGains u = g;
    u.torque_norm_max_Nm = 1e3;
    return u;
  }(), q_big, w0, ref, J, wide);
  ASSERT_GT(raw.tau_body.norm(), g.torque_norm_max_Nm);
  const AttitudeCommand capped = attitudeControl(g, q_big, w0, ref, J, wide);
  EXPECT_TRUE(capped.saturated);
  EXPECT_NEAR(capped.tau_body.norm(), g.torque_norm_max_Nm, 1e-15);
  EXPECT_LT((capped.tau_body.normalized() - raw.tau_body.normalized()).norm(), 1e-12);

  // Then the per-axis clip: the result is clip(normcap(raw)), which differs from normcap(clip(raw)).
  const Vec3 limit(0.015, 0.004, 0.015);
  const AttitudeCommand both = attitudeControl(g, q_big, w0, ref, J, limit);
  EXPECT_TRUE(both.saturated);
  const Vec3 want = capped.tau_body.cwiseMax(-limit).cwiseMin(limit);
  EXPECT_LT((both.tau_body - want).norm(), 1e-15);
  const Vec3 clip_first = raw.tau_body.cwiseMax(-limit).cwiseMin(limit);
  const Vec3 other_order = clip_first * std::min(1.0, g.torque_norm_max_Nm / clip_first.norm());
  EXPECT_GT((other_order - want).norm(), 1e-4);
  for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(both.tau_body(i)), limit(i));

  // Per-axis clip alone: norm below the cap, one axis beyond its limit.
  AttitudeReference r2;
  r2.tau_body = Vec3(0.0, 0.012, 0.0);
  const AttitudeCommand clipped = attitudeControl(g, I, Vec3::Zero(), r2, J, limit);
  EXPECT_TRUE(clipped.saturated);
  EXPECT_DOUBLE_EQ(clipped.tau_body.y(), 0.004);

  // With the project's gains and the robot's limit, a planned torque at a corner of the planning
  // box is flown unchanged.
  AttitudeReference corner;
  corner.tau_body = robot().planning_torque_max.cwiseProduct(Vec3(1.0, -1.0, 1.0));
  const AttitudeCommand c = attitudeControl(configGains(), I, Vec3::Zero(), corner, J, robot().planning_torque_max);
  EXPECT_FALSE(c.saturated);
  EXPECT_LT((c.tau_body - corner.tau_body).norm(), 1e-17);
}

// (b) Step response: from a 0.1 rad error at rest, zero feedforward, no noise. The nonlinear
// 6-DOF loop must match the linear second-order error model the gains define, with the inertia
// estimate's error: the feedback J_hat alpha acts on J, so wn' = wn sqrt(r), zeta' = zeta sqrt(r)
// with r = J_hat / J. Overshoot below 1 % (0.2 % for r = 0.8 by the formula) and the 2 % settling
// time that of the model.
TEST(AttitudeControl, StepResponseIsWellDampedAndSettlesAsDesigned) {
  const AttitudeControlGains g = configGains();
  const Vec3 J = robot().params.inertia_diag;
  const double e0 = 0.1, dt = kControlDt, t_end = 60.0;
  for (int axis = 0; axis < 3; ++axis) {
    for (double ratio : {0.8, 1.0, 1.2}) {
      const Vec3 J_hat = ratio * J;
      const Vec3 u_axis = Vec3::Unit(axis);
      State x = model::makeState(Vec3::Zero(), Vec3::Zero(), Eigen::Quaterniond(Eigen::AngleAxisd(e0, u_axis)),
                                 Vec3::Zero());
      // The linear model: e'' = -wn'^2 e - 2 zeta' wn' e', e(0) = e0 (fine RK4).
      const double wn = g.natural_frequency_radps * std::sqrt(ratio), z = g.damping_ratio * std::sqrt(ratio);
      double me = e0, mv = 0.0, t_settle_model = 0.0, t_settle = 0.0, overshoot = 0.0, model_overshoot = 0.0;
      const int sub = 16;
      for (int k = 0; k * dt < t_end; ++k) {
        const double t = k * dt;
        const Vec3 e = attitudeError(model::quatFromState(x), Eigen::Quaterniond::Identity());
        const double along = e.dot(u_axis);
        overshoot = std::max(overshoot, -along / e0);
        model_overshoot = std::max(model_overshoot, -me / e0);
        if (e.norm() > 0.02 * e0) t_settle = t + dt;
        if (std::abs(me) > 0.02 * e0) t_settle_model = t + dt;
        const AttitudeCommand c = attitudeControl(g, model::quatFromState(x), x.segment<3>(model::kOmega),
                                                  AttitudeReference(), J_hat, robot().planning_torque_max);
        ASSERT_FALSE(c.saturated);
        Input u;
        u << Vec3::Zero(), c.tau_body;
        x = model::rk4Integrate(x, u, robot().params.theta(), dt, 1);
        const double h = dt / sub;
        for (int i = 0; i < sub; ++i) {  // RK4 of the linear model
          auto f = [&](double p, double v) { return -wn * wn * p - 2.0 * z * wn * v; };
          const double k1p = mv, k1v = f(me, mv);
          const double k2p = mv + 0.5 * h * k1v, k2v = f(me + 0.5 * h * k1p, mv + 0.5 * h * k1v);
          const double k3p = mv + 0.5 * h * k2v, k3v = f(me + 0.5 * h * k2p, mv + 0.5 * h * k2v);
          const double k4p = mv + h * k3v, k4v = f(me + h * k3p, mv + h * k3v);
          me += h / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p);
          mv += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
        }
      }
      std::printf("step axis %d J_hat/J %.1f: overshoot %.3f %% (model %.3f %%), 2%% settling %.2f s (model %.2f s)\n",
                  axis, ratio, 100 * overshoot, 100 * model_overshoot, t_settle, t_settle_model);
      EXPECT_LT(overshoot, 0.01);
      EXPECT_LT(overshoot, model_overshoot + 0.002);
      EXPECT_NEAR(t_settle, t_settle_model, 0.05 * t_settle_model) << axis << " " << ratio;
    }
  }
  // For zeta = 1 and an exact estimate the model's settling time is 5.834 / wn.
  EXPECT_DOUBLE_EQ(g.damping_ratio, 1.0);
}

// (a) The plan's torques are flown: a plan exciting inertia with torque sinusoids in the local
// planner's band (cold-start periods 1.8, 2.4, 3.6 s; 0.9 of the planning limit; 0.3 s hold),
// made with an inertia estimate 20 % off per axis (+, -, +), flown on the true robot with that
// estimate in the controller, gyro noise 1e-3 rad/s, attitude noise 1e-3 rad, disturbance 1e-5 N m.
TEST(AttitudeControl, FliesThePlannedExcitation) {
  const AttitudeControlGains g = configGains();
  const Vec3 J = robot().params.inertia_diag;
  const Vec3 J_hat = J.cwiseProduct(Vec3(1.2, 0.8, 1.2));
  const PlannedExcitation plan = makeExcitation(J_hat, Vec3(1.8, 2.4, 3.6), Vec3(0.0, 1.0, 2.0),
                                                0.9 * robot().planning_torque_max, 3);
  const FlightResult r = fly(plan, controllerWith(g, J_hat), FlightNoise(), 7);
  const double att_excursion = plannedAttitudeRms(plan);
  std::printf("planned excitation: correlation applied/planned [%.4f %.4f %.4f], RMS(applied - planned) / "
              "RMS(planned) [%.3f %.3f %.3f], attitude error RMS %.2f mrad "
              "(max %.2f; planned attitude RMS %.1f mrad), rate error RMS %.3f mrad/s (planned rate RMS %.1f mrad/s), "
              "hold RMS %.2f mrad, saturated %d/%d ticks\n",
              r.correlation(0), r.correlation(1), r.correlation(2), r.torque_deviation(0), r.torque_deviation(1),
              r.torque_deviation(2), 1e3 * r.attitude_rms_rad, 1e3 * r.attitude_max_rad,
              1e3 * att_excursion, 1e3 * r.rate_rms_radps, 1e3 * r.planned_rate_rms_radps, 1e3 * r.hold_attitude_rms_rad,
              r.saturated_ticks, r.ticks);
  // The robot responds to the planned torque by J_hat / J, so at the excitation frequencies (above
  // the feedback's bandwidth) its motion differs from the plan's by up to |J_hat / J - 1| = 0.2 of
  // the planned motion: the applied torque stays the planned one (the feedback adds less than that
  // fraction), and the attitude and rate errors stay within that fraction of the planned motion
  // (the feedback removes the slow part of the deviation and amplifies none).
  const double rel = 0.2;
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(r.correlation(i), 0.9) << "axis " << i;
    EXPECT_LT(r.torque_deviation(i), rel) << "axis " << i;
  }
  EXPECT_LT(r.attitude_rms_rad, rel * att_excursion);
  EXPECT_LT(r.rate_rms_radps, rel * r.planned_rate_rms_radps);
  // After the plan the pose is held to the noise level (attitude noise 1 mrad per axis).
  EXPECT_LT(r.hold_attitude_rms_rad, 2e-3);
  EXPECT_EQ(r.saturated_ticks, 0);
}

// (d) The same over seeds: periods drawn from the cold-start grid, random phases, inertia error
// +-20 % with random signs per axis, noise and disturbance from the seed.
TEST(AttitudeControl, FliesThePlannedExcitationOverSeeds) {
  const AttitudeControlGains g = configGains();
  const Vec3 J = robot().params.inertia_diag;
  const double grid[5] = {1.2, 1.8, 2.4, 3.6, 4.8};
  double worst_corr = 1.0, worst_att = 0.0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    std::mt19937 rng(100 + seed);
    std::uniform_int_distribution<int> pick(0, 4);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
    Vec3 period, ph, err;
    for (int i = 0; i < 3; ++i) {
      period(i) = grid[pick(rng)];
      ph(i) = phase(rng);
      err(i) = (rng() % 2 == 0) ? 1.2 : 0.8;
    }
    const Vec3 J_hat = J.cwiseProduct(err);
    const PlannedExcitation plan = makeExcitation(J_hat, period, ph, 0.9 * robot().planning_torque_max, 2);
    const FlightResult r = fly(plan, controllerWith(g, J_hat), FlightNoise(), seed);
    const double att_excursion = plannedAttitudeRms(plan);
    std::printf("seed %u periods [%.1f %.1f %.1f] s, J_hat/J [%.1f %.1f %.1f]: correlation [%.4f %.4f %.4f] "
                "(torque deviation max %.3f), "
                "attitude RMS %.2f mrad (planned %.1f), rate RMS %.3f mrad/s (planned %.1f), hold %.2f mrad\n",
                seed, period(0), period(1), period(2), err(0), err(1), err(2), r.correlation(0), r.correlation(1),
                r.correlation(2), r.torque_deviation.maxCoeff(), 1e3 * r.attitude_rms_rad, 1e3 * att_excursion, 1e3 * r.rate_rms_radps,
                1e3 * r.planned_rate_rms_radps, 1e3 * r.hold_attitude_rms_rad);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(r.correlation(i), 0.9) << "seed " << seed << " axis " << i;
      EXPECT_LT(r.torque_deviation(i), 0.2) << "seed " << seed << " axis " << i;
    }
    EXPECT_LT(r.attitude_rms_rad, 0.2 * att_excursion) << seed;
    EXPECT_LT(r.rate_rms_radps, 0.2 * r.planned_rate_rms_radps) << seed;
    EXPECT_LT(r.hold_attitude_rms_rad, 2e-3) << seed;
    worst_corr = std::min(worst_corr, r.correlation.minCoeff());
    worst_att = std::max(worst_att, r.attitude_rms_rad);
  }
  std::printf("over 8 seeds: worst correlation %.4f, worst attitude RMS %.2f mrad\n", worst_corr, 1e3 * worst_att);
}

// Closed loop from arbitrary attitudes (hold, zero feedforward) with the torque caps active at
// first: the robot reaches the reference and the caps hold throughout.
TEST(AttitudeControl, ConvergesFromLargeErrors) {
  const AttitudeControlGains g = configGains();
  const Vec3 J = robot().params.inertia_diag;
  const Vec3 limit = robot().planning_torque_max;
  std::mt19937 rng(4);
  std::normal_distribution<double> nd(0.0, 1.0);
  AttitudeReference ref;
  ref.q_world_body = Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitZ()));
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::Quaterniond q0(nd(rng), nd(rng), nd(rng), nd(rng));
    q0.normalize();
    State x = model::makeState(Vec3::Zero(), Vec3::Zero(), q0, 0.02 * Vec3(nd(rng), nd(rng), nd(rng)));
    bool ever_saturated = false;
    for (int k = 0; k < 62 * 120; ++k) {  // 120 s at the command rate
      const AttitudeCommand c =
          attitudeControl(g, model::quatFromState(x), x.segment<3>(model::kOmega), ref, 0.9 * J, limit);
      ever_saturated = ever_saturated || c.saturated;
      ASSERT_LE(c.tau_body.norm(), g.torque_norm_max_Nm * (1 + 1e-12));
      for (int i = 0; i < 3; ++i) ASSERT_LE(std::abs(c.tau_body(i)), limit(i));
      Input u;
      u << Vec3::Zero(), c.tau_body;
      x = model::rk4Integrate(x, u, robot().params.theta(), kControlDt, 1);
    }
    EXPECT_LT(attitudeError(model::quatFromState(x), ref.q_world_body).norm(), 1e-3) << trial;
    EXPECT_LT(x.segment<3>(model::kOmega).norm(), 1e-3);
    if (attitudeError(q0, ref.q_world_body).norm() > 1.9) {
      EXPECT_TRUE(ever_saturated) << trial;
    }
  }
}
