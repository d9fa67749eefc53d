// Every analytic derivative of the planner's NLP against central finite differences.
#include <random>

#include <gtest/gtest.h>

#include "rattle/local_planner/dual.h"
#include "rattle/local_planner/information.h"
#include "rattle/local_planner/planner_nlp.h"
#include "rattle/local_planner/stage_model.h"
#include "rattle/model/config.h"
#include "rattle/model/rigid_body.h"

using namespace rattle;
using namespace rattle::local_planner;
using model::Input;

namespace {

struct Rng {
  std::mt19937 gen;
  explicit Rng(unsigned seed) : gen(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen); }
  Vec3 vec3(double a) { return Vec3(uniform(-a, a), uniform(-a, a), uniform(-a, a)); }
  State state() {
    Eigen::Quaterniond q(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    return model::makeState(vec3(1.0), vec3(0.1), q.normalized(), vec3(0.2));
  }
  Input input() {
    Input u;
    u << vec3(0.15), vec3(0.015);
    return u;
  }
};

const Theta kTheta = (Theta() << 9.58, 0.153, 0.143, 0.162).finished();

// The estimator's measurement model on the ISS scenario (sensor noise, process noise held 16 ms).
model::MeasurementModel issModel() {
  model::MeasurementModel mm;
  mm.origin = "test";
  mm.rate_hz = 62.5;
  mm.attitude_sigma = 1e-3;
  mm.velocity_sigma = 2.2e-3;
  mm.omega_sigma = 1e-3;
  mm.accel_sigma = 2.2e-3;
  mm.force_psd = Vec3::Constant(1e-8 / 62.5);
  mm.torque_psd = Vec3::Constant(1e-10 / 62.5);
  return mm;
}

// d (2 vec(qhat^* q)) / dq at q = qhat, w-first: maps quaternion sensitivities to the body-frame
// attitude error.
Eigen::Matrix<double, 3, 4> attitudeErrorOfQuat(const Eigen::Vector4d& q) {
  Eigen::Matrix<double, 3, 4> E;
  const Vec3 qv = q.tail<3>();
  E.col(0) = -2.0 * qv;
  E.rightCols<3>() = 2.0 * (q(0) * Mat3::Identity() - model::skew(qv));
  return E;
}

NlpProblem smallProblem(Rng& rng, const Theta& gamma, FisherVariant variant) {
  NlpProblem p;
  p.N = 4;
  p.dt = 0.3;
  p.theta = kTheta;
  p.x0 = rng.state();
  for (int k = 0; k <= p.N; ++k) p.reference.push_back(rng.state());
  p.q_stage << 10, 10, 10, 5, 5, 5, 1, 1, 1, 1, 1, 1, 1;
  p.q_terminal = 10.0 * p.q_stage;
  p.r_input.setOnes();
  LocalPlannerSettings s;
  s.fisher_variant = variant;
  const Mat4 P = (Theta() << 15.0, 0.005, 0.004, 0.006).finished().asDiagonal();
  p.information = InformationCost::make(s, P, gamma);
  p.fisher_model = FisherModel::make(issModel(), kTheta, p.dt, p.N, 10.0);  // non-zero filter gains
  for (int q = 0; q < kNf; ++q) {
    int a, b;
    fisherEntry(q, &a, &b);
    p.fisher_scale(q) = 1.0 / std::sqrt(s.weighting.variance_floor(a) * s.weighting.variance_floor(b));
  }
  NlpProblem::Obstacle o1;
  o1.center_world = Vec3(0.5, -0.2, 0.1);
  o1.shape = Vec3(0.25, 0.0025, 4.0).asDiagonal();
  NlpProblem::Obstacle o2;
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  o2.center_world = Vec3(-0.3, 0.4, 0.2);
  o2.shape = R * Vec3(0.04, 0.09, 0.16).asDiagonal() * R.transpose();
  p.obstacles = {o1, o2};
  p.terminal_brake_accel = 0.01;  // node N's rows carry the braking term (random v: both signs of u^T v)
  p.terminal_brake_normal = {Vec3(0.0, 1.0, 0.0), Vec3(1.0, -2.0, 2.0) / 3.0};
  return p;
}

Eigen::VectorXd randomPoint(const PlannerNlp& nlp, Rng& rng) {
  Eigen::VectorXd w(nlp.numVariables());
  const int N = nlp.problem().N;
  for (int k = 0; k <= N; ++k) {
    const int b = nlp.blockIndex(k);
    w.segment<13>(b) = rng.state();
    // Sensitivities of plan size (the Fisher totals, ~1e6-1e7 SI, stay where central differences are accurate).
    for (int i = 0; i < 18; ++i) w(b + PlannerNlp::kS + i) = rng.uniform(-0.3, 0.3);
    w.segment<3>(b + PlannerNlp::kW) = rng.vec3(0.05);
    w.segment<6>(b + PlannerNlp::kU) = rng.input();
  }
  // Fisher entries: a positive definite scaled matrix.
  Mat4 A = Mat4::Random();
  const Mat4 F = A * A.transpose() + Mat4::Identity();
  w.segment<kNf>(nlp.fisherIndex()) = packFisher(F);
  for (int i = nlp.normalIndex(1, 0); i < nlp.numVariables(); i += 3) w.segment<3>(i) = rng.vec3(1.0).normalized();
  return w;
}

double step(double x) { return 1e-6 * std::max(1.0, std::abs(x)); }

Eigen::MatrixXd denseJacobian(const PlannerNlp& nlp, const Eigen::VectorXd& w) {
  const int nnz = nlp.jacobian(nullptr, nullptr, nullptr, nullptr);
  std::vector<int> r(nnz), c(nnz);
  std::vector<double> v(nnz);
  nlp.jacobian(nullptr, r.data(), c.data(), nullptr);
  nlp.jacobian(w.data(), nullptr, nullptr, v.data());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(nlp.numConstraints(), nlp.numVariables());
  for (int i = 0; i < nnz; ++i) J(r[i], c[i]) += v[i];
  return J;
}

}  // namespace

TEST(StageModel, RigidStepEqualsModelRk4) {
  Rng rng(1);
  const double I[3] = {kTheta(1), kTheta(2), kTheta(3)};
  for (int t = 0; t < 50; ++t) {
    const State x = rng.state();
    const Input u = rng.input();
    State y;
    rk4Rigid(x.data(), u.data(), 1.0 / kTheta(0), I, 0.3, y.data());
    EXPECT_LT((y - model::rk4Step(x, u, kTheta, 0.3)).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(StageModel, WorldForceHessianEqualsSecondOrderDual) {
  Rng rng(6);
  for (int t = 0; t < 20; ++t) {
    using D = Dual<7, true>;
    const Eigen::Vector4d q = Eigen::Vector4d::Random() * 1.1;  // not unit: the form is exact anyway
    const Vec3 f = rng.vec3(0.15), l = rng.vec3(1.0);
    D qd[4], fd[3], out[3];
    for (int i = 0; i < 4; ++i) qd[i] = D::variable(q(i), i);
    for (int i = 0; i < 3; ++i) fd[i] = D::variable(f(i), 4 + i);
    worldForce(qd, fd, out);
    const Eigen::Matrix<double, 7, 7> ref = l(0) * out[0].h + l(1) * out[1].h + l(2) * out[2].h;
    EXPECT_LT((worldForceHessian(q.data(), f.data(), l.data()) - ref).cwiseAbs().maxCoeff(), 1e-14) << ref;
  }
}

TEST(StageModel, SensitivityRecursionEqualsRk4StepJacobians) {
  // S_{k+1} = A_k S_k + G_k with rk4Step's exact Jacobians, full 13x4, against the planner's
  // attitude information recursion with zero filter gains: its S_w is the 3x3 omega/inertia
  // block (the omega rows do not depend on the mass) and its S_phi the body-frame attitude error
  // of the quaternion/inertia block.
  Rng rng(2);
  const double I[3] = {kTheta(1), kTheta(2), kTheta(3)};
  const double no_gain[12] = {0.0};
  State x = rng.state();
  Eigen::Matrix<double, 13, 4> S_full = Eigen::Matrix<double, 13, 4>::Zero();
  double z[kNz] = {x(10), x(11), x(12)};
  for (int k = 0; k < 20; ++k) {
    const Input u = rng.input();
    model::StateJac A;
    model::ThetaJac G;
    const State xn = model::rk4Step(x, u, kTheta, 0.3, Vec3::Zero(), &A, nullptr, &G);
    S_full = A * S_full + G;
    double out[kNz];
    rk4AttitudeInformation(z, u.data() + 3, I, no_gain, 0.3, out);
    for (int i = 0; i < kNz; ++i) z[i] = out[i];
    x = xn;
    const Eigen::Matrix<double, 3, 3> Sphi = attitudeErrorOfQuat(x.segment<4>(6)) * S_full.block<4, 3>(6, 1);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(z[r], x(10 + r), 1e-13);
      EXPECT_NEAR(S_full(10 + r, 0), 0.0, 1e-13);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(z[3 + 3 * r + c], S_full(10 + r, 1 + c), 1e-9 * (1 + std::abs(S_full(10 + r, 1 + c))));
        // RK4 of the error-state ODE against the error of RK4's quaternion: equal to O(dt^5).
        EXPECT_NEAR(z[12 + 3 * r + c], Sphi(r, c), 2e-4 * (1 + Sphi.cwiseAbs().maxCoeff())) << "step " << k;
      }
    }
  }
}

TEST(StageModel, AttitudeInformationReverseModeEqualsJacobianTranspose) {
  Rng rng(5);
  const double I[3] = {kTheta(1), kTheta(2), kTheta(3)};
  const auto gains = issModel().motionFilterGains(kTheta, 5.0, 0.3, 1);
  for (int t = 0; t < 20; ++t) {
    using D = Dual<kNz + 3, false>;
    D z[kNz], tau[3], out[kNz];
    double zv[kNz], tv[3], lambda[kNz];
    const Vec3 w = rng.vec3(0.2), tq = rng.vec3(0.015);
    for (int i = 0; i < kNz; ++i) zv[i] = i < 3 ? w(i) : rng.uniform(-2.0, 2.0);
    for (int i = 0; i < 3; ++i) tv[i] = tq(i);
    for (int i = 0; i < kNz; ++i) lambda[i] = rng.uniform(-1.0, 1.0);
    for (int i = 0; i < kNz; ++i) z[i] = D::variable(zv[i], i);
    for (int i = 0; i < 3; ++i) tau[i] = D::variable(tv[i], kNz + i);
    rk4AttitudeInformation(z, tau, I, gains[0].attitude.data(), 0.3, out);
    double zb[kNz], tb[3];
    rk4AttitudeInformationVjp(zv, tv, I, gains[0].attitude.data(), 0.3, lambda, zb, tb);
    for (int j = 0; j < kNz + 3; ++j) {
      double ref = 0.0;
      for (int i = 0; i < kNz; ++i) ref += lambda[i] * out[i].g(j);
      EXPECT_NEAR(j < kNz ? zb[j] : tb[j - kNz], ref, 1e-12 * (1.0 + std::abs(ref))) << "variable " << j;
    }
  }
}

TEST(StageModel, ReverseModeGradientEqualsJacobianTranspose) {
  Rng rng(3);
  const double I[3] = {kTheta(1), kTheta(2), kTheta(3)};
  for (int t = 0; t < 20; ++t) {
    const State x = rng.state();
    const Input u = rng.input();
    Eigen::Matrix<double, 13, 1> lambda = Eigen::Matrix<double, 13, 1>::Random();
    model::StateJac A;
    model::InputJac B;
    model::rk4Step(x, u, kTheta, 0.3, Vec3::Zero(), &A, &B, nullptr);
    State xb;
    Input ub;
    rk4RigidVjp(x.data(), u.data(), 1.0 / kTheta(0), I, 0.3, lambda.data(), xb.data(), ub.data());
    EXPECT_LT((xb - A.transpose() * lambda).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((ub - B.transpose() * lambda).cwiseAbs().maxCoeff(), 1e-12);
  }
}

class InformationCostTest : public ::testing::TestWithParam<FisherVariant> {};

TEST_P(InformationCostTest, GradientAndHessianMatchFiniteDifferences) {
  LocalPlannerSettings s;
  s.fisher_variant = GetParam();
  const Mat4 P = (Theta() << 2.0, 0.005, 0.004, 0.006).finished().asDiagonal();
  const InformationCost cost = InformationCost::make(s, P, (Theta() << 50, 20, 18, 12).finished());
  Rng rng(4);
  for (int t = 0; t < 10; ++t) {
    Mat4 A = Mat4::Random();
    FisherVec f = packFisher(A * A.transpose() * 100.0 + 10.0 * Mat4::Identity());
    FisherVec g;
    FisherHess H;
    cost.evaluate(f, &g, &H);
    for (int p = 0; p < kNf; ++p) {
      const double h = step(f(p)) * 10;
      FisherVec fp = f, fm = f;
      fp(p) += h;
      fm(p) -= h;
      FisherVec gp, gm;
      const double num = (cost.evaluate(fp, &gp, nullptr) - cost.evaluate(fm, &gm, nullptr)) / (2 * h);
      EXPECT_NEAR(g(p), num, 1e-6 * std::max(1e-6, std::abs(num)) + 1e-12);
      const FisherVec hcol = (gp - gm) / (2 * h);
      for (int q = 0; q < kNf; ++q) EXPECT_NEAR(H(q, p), hcol(q), 1e-5 * std::max(1e-8, hcol.cwiseAbs().maxCoeff()));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, InformationCostTest,
                         ::testing::Values(FisherVariant::kPriorAware, FisherVariant::kPlain));

TEST(PlanFisher, MassInformationFromAccelerationAndVelocity) {
  const model::MeasurementModel mm = issModel();
  const double dt = 0.3, m = kTheta(0);
  const int N = 10;
  FisherModel fm = FisherModel::make(mm, kTheta, dt, N, 20.0);
  std::vector<State> x(N + 1, model::makeState(Vec3::Zero(), Vec3::Zero(), Eigen::Quaterniond::Identity(), Vec3::Zero()));
  std::vector<Input> u(N, Input::Zero());
  EXPECT_TRUE(planFisher(x, u, kTheta, dt, fm).isZero(0.0));
  // A constant body force 0.1 N on x from rest: v_k = k dt F / m.
  for (auto& uk : u) uk(0) = 0.1;
  for (int k = 0; k <= N; ++k) x[k] = model::rk4Step(x[0], Input(u[0]), kTheta, k * dt);
  const double ns = dt * mm.rate_hz;
  const double accel = N * 0.01 * ns / (std::pow(m, 4) * mm.accel_sigma * mm.accel_sigma);
  // Without filter gains w_k = v_k - v_0: hand formula with the trapezoid weights.
  FisherModel plain = fm;
  for (int k = 0; k < N; ++k) {
    plain.gain[k].fill(0.0);
    plain.vel_decay[k] = 1.0;
    plain.vel_gain[k] = 1.0;
  }
  double vel = 0.0;
  for (int k = 1; k <= N; ++k) vel += (k < N ? 1.0 : 0.5) * std::pow(k * dt * 0.1 / m, 2);
  vel *= ns / (m * m * mm.velocity_sigma * mm.velocity_sigma);
  const Mat4 F0 = planFisher(x, u, kTheta, dt, plain);
  EXPECT_NEAR(F0(0, 0), accel + vel, 1e-9 * (accel + vel));
  EXPECT_TRUE((F0.bottomRightCorner<3, 3>().isZero(0.0)));
  // The filter absorbs part of the velocity change (gain about 1 / (20 s + t)): less, but more
  // than the accelerometer alone.
  const double F = planFisher(x, u, kTheta, dt, fm)(0, 0);
  EXPECT_LT(F, F0(0, 0));
  EXPECT_GT(F, accel + 0.7 * vel);
  EXPECT_GT(fm.vel_decay[0], std::exp(-dt / 20.0) - 0.01);
  EXPECT_LT(fm.vel_decay[0], std::exp(-dt / 25.0));
}

TEST(PlanFisher, InertiaInformationFromRateAndAttitude) {
  const model::MeasurementModel mm = issModel();
  const double dt = 0.3;
  const int N = 20;
  const FisherModel fm = FisherModel::make(mm, kTheta, dt, N, 20.0);
  std::vector<State> x(N + 1);
  std::vector<Input> u(N, Input::Zero());
  x[0] = model::makeState(Vec3::Zero(), Vec3::Zero(), Eigen::Quaterniond::Identity(), Vec3::Zero());
  for (int k = 0; k < N; ++k) {
    u[k](5) = k < N / 2 ? 0.01 : -0.01;  // spin up and down about z
    x[k + 1] = model::rk4Step(x[k], u[k], kTheta, dt);
  }
  const Mat4 F = planFisher(x, u, kTheta, dt, fm);
  EXPECT_GT(F(3, 3), 0.0);
  EXPECT_NEAR(F(1, 1), 0.0, 1e-12 * F(3, 3));  // rotation about z only: no information on Ixx, Iyy
  EXPECT_NEAR(F(0, 0), 0.0, 0.0);
  // Rate-only model (no attitude channel): the attitude adds information.
  model::MeasurementModel rate_only = mm;
  rate_only.use_attitude = false;
  const Mat4 Fw = planFisher(x, u, kTheta, dt, FisherModel::make(rate_only, kTheta, dt, N, 20.0));
  EXPECT_GT(F(3, 3), 1.5 * Fw(3, 3));
  // Plain sensitivity sum (gains zero): the filtered information is below it.
  FisherModel plain = fm;
  for (auto& g : plain.gain) g.fill(0.0);
  EXPECT_LT(F(3, 3), planFisher(x, u, kTheta, dt, plain)(3, 3));
}

// motionFilterGains skips the warm-up samples that leave a settled axis's covariance unchanged: the
// same gains, to the last bit, as a plain recursion over every sample (written out here), for tracks
// shorter and longer than the axes take to settle.
TEST(MeasurementModel, MotionFilterGainsSkipSettledAxes) {
  using Mat2 = Eigen::Matrix2d;
  const model::MeasurementModel mm = issModel();
  for (const double tracked : {5.0, 60.0, 600.0}) {
    const double step = 0.3;
    const int steps = 40;
    const auto fast = mm.motionFilterGains(kTheta, tracked, step, steps);
    // The recursion, every sample stepped.
    const double h = 1.0 / mm.rate_hz;
    const double wv = mm.velocityWeight(), wa = mm.attitudeWeight(), ww = mm.omegaWeight();
    const double qv = mm.force_psd.mean() / (kTheta(0) * kTheta(0)) * h;
    Mat2 Hinfo = Mat2::Zero();
    Hinfo(0, 0) = wa;
    Hinfo(1, 1) = ww;
    double pv = mm.velocity_sigma * mm.velocity_sigma;
    Mat2 pa[3], Q[3], A;
    A << 1.0, h, 0.0, 1.0;
    for (int i = 0; i < 3; ++i) {
      pa[i] = Eigen::Vector2d(mm.attitude_sigma * mm.attitude_sigma, mm.omega_sigma * mm.omega_sigma).asDiagonal();
      Q[i] = Mat2::Zero();
      Q[i](1, 1) = mm.torque_psd(i) / (kTheta(1 + i) * kTheta(1 + i)) * h;
    }
    auto sample = [&](model::MeasurementModel::Gains* acc) {
      pv = 1.0 / (1.0 / (pv + qv) + wv);
      if (acc) acc->velocity += pv * wv * mm.rate_hz;
      for (int i = 0; i < 3; ++i) {
        const Mat2 prior = A * pa[i] * A.transpose() + Q[i];
        pa[i] = (prior.inverse() + Hinfo).inverse();
        pa[i] = 0.5 * (pa[i] + pa[i].transpose());
        if (acc) {
          const Mat2 K = pa[i] * Eigen::Vector2d(wa, ww).asDiagonal() * mm.rate_hz;
          for (int e = 0; e < 4; ++e) acc->attitude[4 * i + e] += K(e / 2, e % 2);
        }
      }
    };
    const long n_pre = std::lround(tracked * mm.rate_hz);
    for (long j = 0; j < n_pre; ++j) sample(nullptr);
    long j = 1;
    for (int k = 0; k < steps; ++k) {
      model::MeasurementModel::Gains g;
      int n = 0;
      while (static_cast<double>(j) * h <= (k + 1) * step + 1e-12) {
        sample(&g);
        ++n;
        ++j;
      }
      g.velocity /= n;
      for (double& a : g.attitude) a /= n;
      ASSERT_EQ(fast[static_cast<size_t>(k)].velocity, g.velocity) << "tracked " << tracked << " s, step " << k;
      for (int e = 0; e < 12; ++e) {
        ASSERT_EQ(fast[static_cast<size_t>(k)].attitude[static_cast<size_t>(e)], g.attitude[static_cast<size_t>(e)])
            << "tracked " << tracked << " s, step " << k << ", entry " << e;
      }
    }
  }
}

TEST(MeasurementModel, MissingOrBadValuesNameTheField) {
  model::MeasurementModel none;
  none.origin = "estimator.yaml";
  try {
    none.validate();
    FAIL() << "no error for an unset model";
  } catch (const model::ConfigError& e) {
    EXPECT_EQ(e.file(), "estimator.yaml");
    EXPECT_EQ(e.field(), "measurement_noise.rate_hz");
  }
  model::MeasurementModel bad = issModel();
  bad.omega_sigma = -1.0;
  EXPECT_THROW(bad.validate(), model::ConfigError);
}

class NlpDerivativeTest : public ::testing::TestWithParam<unsigned> {};

TEST_P(NlpDerivativeTest, ObjectiveGradient) {
  Rng rng(GetParam());
  PlannerNlp nlp(smallProblem(rng, (Theta() << 50, 20, 20, 20).finished(), FisherVariant::kPriorAware));
  const Eigen::VectorXd w = randomPoint(nlp, rng);
  Eigen::VectorXd g(nlp.numVariables());
  nlp.objectiveGradient(w.data(), g.data());
  for (int i = 0; i < nlp.numVariables(); ++i) {
    Eigen::VectorXd wp = w, wm = w;
    const double h = step(w(i));
    wp(i) += h;
    wm(i) -= h;
    const double num = (nlp.objective(wp.data()) - nlp.objective(wm.data())) / (2 * h);
    EXPECT_NEAR(g(i), num, 1e-5 * std::max(1.0, std::abs(num))) << "variable " << i;
  }
}

TEST_P(NlpDerivativeTest, ConstraintJacobian) {
  Rng rng(GetParam());
  PlannerNlp nlp(smallProblem(rng, (Theta() << 50, 20, 20, 20).finished(), FisherVariant::kPriorAware));
  const Eigen::VectorXd w = randomPoint(nlp, rng);
  const Eigen::MatrixXd J = denseJacobian(nlp, w);
  Eigen::VectorXd cp(nlp.numConstraints()), cm(nlp.numConstraints());
  for (int i = 0; i < nlp.numVariables(); ++i) {
    Eigen::VectorXd wp = w, wm = w;
    const double h = step(w(i));
    wp(i) += h;
    wm(i) -= h;
    nlp.constraints(wp.data(), cp.data());
    nlp.constraints(wm.data(), cm.data());
    const Eigen::VectorXd num = (cp - cm) / (2 * h);
    for (int r = 0; r < nlp.numConstraints(); ++r) {
      EXPECT_NEAR(J(r, i), num(r), 1e-6 * std::max(1.0, std::abs(num(r)))) << "row " << r << " col " << i;
    }
  }
}

TEST_P(NlpDerivativeTest, LagrangianHessian) {
  Rng rng(GetParam());
  for (FisherVariant variant : {FisherVariant::kPriorAware, FisherVariant::kPlain}) {
    PlannerNlp nlp(smallProblem(rng, (Theta() << 50, 20, 20, 20).finished(), variant));
    const Eigen::VectorXd w = randomPoint(nlp, rng);
    const Eigen::VectorXd lambda = Eigen::VectorXd::Random(nlp.numConstraints());
    const double sigma = 0.7;
    const int nnz = nlp.hessian(nullptr, 0.0, nullptr, nullptr, nullptr, nullptr);
    std::vector<int> r(nnz), c(nnz);
    std::vector<double> v(nnz);
    nlp.hessian(nullptr, 0.0, nullptr, r.data(), c.data(), nullptr);
    nlp.hessian(w.data(), sigma, lambda.data(), nullptr, nullptr, v.data());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nlp.numVariables(), nlp.numVariables());
    for (int i = 0; i < nnz; ++i) {
      ASSERT_GE(r[i], c[i]) << "lower triangle only";
      H(r[i], c[i]) += v[i];
      if (r[i] != c[i]) H(c[i], r[i]) += v[i];
    }
    // Finite differences of the analytic gradient of the Lagrangian, sigma grad f + J^T lambda.
    auto gradL = [&](const Eigen::VectorXd& x) {
      Eigen::VectorXd g(nlp.numVariables());
      nlp.objectiveGradient(x.data(), g.data());
      return Eigen::VectorXd(sigma * g + denseJacobian(nlp, x).transpose() * lambda);
    };
    for (int i = 0; i < nlp.numVariables(); ++i) {
      Eigen::VectorXd wp = w, wm = w;
      const double h = step(w(i));
      wp(i) += h;
      wm(i) -= h;
      const Eigen::VectorXd col = (gradL(wp) - gradL(wm)) / (2 * h);
      for (int j = 0; j < nlp.numVariables(); ++j) {
        EXPECT_NEAR(H(j, i), col(j), 1e-5 * std::max(1.0, std::abs(col(j)))) << "entry " << j << ", " << i;
      }
    }
  }
}

// The stage rows of the Jacobian against the step maps' own full derivatives, to round-off: the
// dynamics rows against rk4Step's analytic Jacobians, the attitude information rows against a
// dual seeded on all of Psi's 24 variables (the NLP uses 6 directions and the column map).
TEST_P(NlpDerivativeTest, StageJacobianRowsEqualFullStepDerivatives) {
  Rng rng(GetParam());
  PlannerNlp nlp(smallProblem(rng, (Theta() << 50, 20, 20, 20).finished(), FisherVariant::kPriorAware));
  const Eigen::VectorXd w = randomPoint(nlp, rng);
  const Eigen::MatrixXd J = denseJacobian(nlp, w);
  const NlpProblem& p = nlp.problem();
  const double I[3] = {kTheta(1), kTheta(2), kTheta(3)};
  for (int k = 0; k < p.N; ++k) {
    const int b = nlp.blockIndex(k);
    const int row = PlannerNlp::kRowsPerStage * k;
    const State x = w.segment<13>(b);
    const Input u = w.segment<6>(b + PlannerNlp::kU);
    model::StateJac A;
    model::InputJac B;
    model::rk4Step(x, u, kTheta, p.dt, Vec3::Zero(), &A, &B, nullptr);
    EXPECT_LT((J.block<13, 13>(row, b) + A).cwiseAbs().maxCoeff(), 1e-12) << "stage " << k;
    EXPECT_LT((J.block<13, 6>(row, b + PlannerNlp::kU) + B).cwiseAbs().maxCoeff(), 1e-12) << "stage " << k;
    using D = Dual<kNz + 3, false>;
    D z[kNz], tau[3], out[kNz];
    for (int i = 0; i < kNz; ++i) z[i] = D::variable(w(b + 10 + i), i);  // omega, S_w, S_phi
    for (int i = 0; i < 3; ++i) tau[i] = D::variable(w(b + PlannerNlp::kU + 3 + i), kNz + i);
    rk4AttitudeInformation(z, tau, I, p.fisher_model.gain[static_cast<size_t>(k)].data(), p.dt, out);
    for (int i = 0; i < 18; ++i) {
      const int r = row + 13 + i;
      for (int j = 0; j < kNz + 3; ++j) {
        const int col = j < kNz ? b + 10 + j : b + PlannerNlp::kU + 3 + (j - kNz);
        EXPECT_NEAR(-J(r, col), out[3 + i].g(j), 1e-12 * (1.0 + std::abs(out[3 + i].g(j))))
            << "stage " << k << " row " << i << " variable " << j;
      }
    }
  }
}

// hessian() reuses the stage forward passes of the last jacobian() only at the same point: at
// another point, after setProblem() with another model, and with no jacobian() call at all its
// values equal those of a fresh PlannerNlp evaluated there.
TEST_P(NlpDerivativeTest, HessianReusesJacobianPassesOnlyAtTheSamePoint) {
  Rng rng(GetParam());
  NlpProblem p = smallProblem(rng, (Theta() << 50, 20, 20, 20).finished(), FisherVariant::kPriorAware);
  p.force_constraint = WorldForceConstraint::kWorldBox;
  PlannerNlp nlp(p);
  const Eigen::VectorXd w1 = randomPoint(nlp, rng);
  Eigen::VectorXd w2 = w1;
  w2(nlp.blockIndex(1) + 11) += 1e-3;  // omega of stage 1 only
  w2(nlp.blockIndex(2) + PlannerNlp::kS + 4) += 1e-3;  // an S_w entry of stage 2 only
  const Eigen::VectorXd lambda = Eigen::VectorXd::Random(nlp.numConstraints());
  const int nnz = nlp.hessianNonzeros();
  auto fresh = [&](const NlpProblem& prob, const Eigen::VectorXd& w) {
    PlannerNlp other(prob);
    std::vector<double> v(static_cast<size_t>(nnz));
    other.hessian(w.data(), 0.7, lambda.data(), nullptr, nullptr, v.data());
    return v;
  };
  std::vector<double> jv(static_cast<size_t>(nlp.jacobianNonzeros())), hv(static_cast<size_t>(nnz));
  nlp.jacobian(w1.data(), nullptr, nullptr, jv.data());
  nlp.hessian(w1.data(), 0.7, lambda.data(), nullptr, nullptr, hv.data());
  EXPECT_EQ(hv, fresh(p, w1));
  nlp.hessian(w2.data(), 0.7, lambda.data(), nullptr, nullptr, hv.data());
  const std::vector<double> h2 = fresh(p, w2);
  EXPECT_EQ(hv, h2);
  EXPECT_NE(hv, fresh(p, w1));
  nlp.jacobian(w1.data(), nullptr, nullptr, jv.data());
  NlpProblem q = p;
  q.theta(1) *= 1.1;
  q.dt = 0.25;
  nlp.setProblem(q);
  nlp.hessian(w1.data(), 0.7, lambda.data(), nullptr, nullptr, hv.data());
  EXPECT_EQ(hv, fresh(q, w1));
}

INSTANTIATE_TEST_SUITE_P(Seeds, NlpDerivativeTest, ::testing::Values(11u, 12u, 13u));

// The executable world force rows (R(q_k) F_k per world axis, or |F_k|^2): values against the
// model's rotation, then the whole Jacobian and Lagrangian Hessian against finite differences.
class WorldForceDerivativeTest : public ::testing::TestWithParam<WorldForceConstraint> {};

TEST_P(WorldForceDerivativeTest, RowsJacobianAndHessian) {
  Rng rng(21);
  NlpProblem p = smallProblem(rng, (Theta() << 50, 20, 20, 20).finished(), FisherVariant::kPriorAware);
  p.force_constraint = GetParam();
  p.force_max_world = Vec3(0.07, 0.065, 0.072);
  PlannerNlp nlp(p);
  const int rows = PlannerNlp::forceRowsPerStage(GetParam());
  ASSERT_EQ(nlp.numConstraints(), PlannerNlp(smallProblem(rng, Theta::Zero(), FisherVariant::kPriorAware)).numConstraints() +
                                      rows * p.N);
  Eigen::VectorXd w = randomPoint(nlp, rng);
  // Slightly non-unit quaternions, as an iterate has: the rows must still be exact.
  for (int k = 0; k <= p.N; ++k) w.segment<4>(nlp.blockIndex(k) + 6) *= 1.0 + 0.01 * k;
  Eigen::VectorXd c(nlp.numConstraints());
  nlp.constraints(w.data(), c.data());
  std::vector<double> lo(nlp.numConstraints()), hi(nlp.numConstraints());
  nlp.constraintBounds(lo.data(), hi.data());
  for (int k = 0; k < p.N; ++k) {
    const int b = nlp.blockIndex(k);
    const Vec3 f = w.segment<3>(b + PlannerNlp::kU);
    if (GetParam() == WorldForceConstraint::kWorldBox) {
      const Vec3 expect = model::rotate(w.segment<4>(b + 6), f);
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(c(nlp.forceRow(k) + i), expect(i), 1e-15);
        EXPECT_DOUBLE_EQ(hi[static_cast<size_t>(nlp.forceRow(k) + i)], p.force_max_world(i));
        EXPECT_DOUBLE_EQ(lo[static_cast<size_t>(nlp.forceRow(k) + i)], -p.force_max_world(i));
      }
    } else {
      EXPECT_NEAR(c(nlp.forceRow(k)), f.squaredNorm(), 1e-15);
      EXPECT_DOUBLE_EQ(hi[static_cast<size_t>(nlp.forceRow(k))], 0.065 * 0.065);
    }
  }
  const Eigen::MatrixXd J = denseJacobian(nlp, w);
  Eigen::VectorXd cp(nlp.numConstraints()), cm(nlp.numConstraints());
  const Eigen::VectorXd lambda = Eigen::VectorXd::Random(nlp.numConstraints());
  const int nnz = nlp.hessian(nullptr, 0.0, nullptr, nullptr, nullptr, nullptr);
  std::vector<int> hr(nnz), hc(nnz);
  std::vector<double> hv(nnz);
  nlp.hessian(nullptr, 0.0, nullptr, hr.data(), hc.data(), nullptr);
  nlp.hessian(w.data(), 0.0, lambda.data(), nullptr, nullptr, hv.data());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nlp.numVariables(), nlp.numVariables());
  for (int i = 0; i < nnz; ++i) {
    H(hr[i], hc[i]) += hv[i];
    if (hr[i] != hc[i]) H(hc[i], hr[i]) += hv[i];
  }
  for (int i = 0; i < nlp.numVariables(); ++i) {
    Eigen::VectorXd wp = w, wm = w;
    const double h = step(w(i));
    wp(i) += h;
    wm(i) -= h;
    nlp.constraints(wp.data(), cp.data());
    nlp.constraints(wm.data(), cm.data());
    const Eigen::VectorXd num = (cp - cm) / (2 * h);
    for (int r = nlp.forceRow(0); r < nlp.numConstraints(); ++r) {
      EXPECT_NEAR(J(r, i), num(r), 1e-7 * std::max(1.0, std::abs(num(r)))) << "row " << r << " col " << i;
    }
    // Hessian of lambda^T c alone (sigma = 0), all rows included.
    const Eigen::VectorXd col = (denseJacobian(nlp, wp).transpose() * lambda - denseJacobian(nlp, wm).transpose() * lambda) / (2 * h);
    for (int j = 0; j < nlp.numVariables(); ++j) {
      EXPECT_NEAR(H(j, i), col(j), 1e-5 * std::max(1.0, std::abs(col(j)))) << "entry " << j << ", " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Constraints, WorldForceDerivativeTest,
                         ::testing::Values(WorldForceConstraint::kWorldBox, WorldForceConstraint::kBall));
