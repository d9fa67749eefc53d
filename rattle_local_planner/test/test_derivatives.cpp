// Every analytic derivative of the planner's NLP against central finite differences.
#include <random>

#include <gtest/gtest.h>

#include "rattle/local_planner/information.h"
#include "rattle/local_planner/planner_nlp.h"
#include "rattle/local_planner/stage_model.h"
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
  p.fisher_model = FisherModel::make(s, kTheta(0));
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
  return p;
}

Eigen::VectorXd randomPoint(const PlannerNlp& nlp, Rng& rng) {
  Eigen::VectorXd w(nlp.numVariables());
  const int N = nlp.problem().N;
  for (int k = 0; k <= N; ++k) {
    const int b = nlp.blockIndex(k);
    w.segment<13>(b) = rng.state();
    for (int i = 0; i < 9; ++i) w(b + PlannerNlp::kS + i) = rng.uniform(-2.0, 2.0);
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

TEST(StageModel, SensitivityRecursionEqualsRk4StepJacobians) {
  // S_{k+1} = A_k S_k + G_k with rk4Step's exact Jacobians, full 13x4, against the 3x3 omega/inertia
  // recursion of the planner; the omega rows do not depend on the mass.
  Rng rng(2);
  const double I[3] = {kTheta(1), kTheta(2), kTheta(3)};
  State x = rng.state();
  Eigen::Matrix<double, 13, 4> S_full = Eigen::Matrix<double, 13, 4>::Zero();
  double z[12] = {x(10), x(11), x(12), 0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 20; ++k) {
    const Input u = rng.input();
    model::StateJac A;
    model::ThetaJac G;
    const State xn = model::rk4Step(x, u, kTheta, 0.3, Vec3::Zero(), &A, nullptr, &G);
    S_full = A * S_full + G;
    double out[12];
    rk4Sensitivity(z, u.data() + 3, I, 0.3, out);
    for (int i = 0; i < 12; ++i) z[i] = out[i];
    x = xn;
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(z[r], x(10 + r), 1e-13);
      EXPECT_NEAR(S_full(10 + r, 0), 0.0, 1e-13);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(z[3 + 3 * r + c], S_full(10 + r, 1 + c), 1e-9 * (1 + std::abs(S_full(10 + r, 1 + c))));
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

TEST(PlanFisher, MassInformationFromForcesAndInertiaFromRates) {
  LocalPlannerSettings s;
  const FisherModel fm = FisherModel::make(s, kTheta(0));
  std::vector<State> x(11, model::makeState(Vec3::Zero(), Vec3::Zero(), Eigen::Quaterniond::Identity(), Vec3::Zero()));
  std::vector<Input> u(10, Input::Zero());
  EXPECT_TRUE(planFisher(x, u, kTheta, 0.3, fm).isZero(0.0));
  for (auto& uk : u) uk(0) = 0.1;
  const Mat4 F = planFisher(x, u, kTheta, 0.3, fm);
  // n_s / (m^4 sigma_a^2) sum |F|^2, hand formula.
  EXPECT_NEAR(F(0, 0), 10 * 0.01 * 0.3 * 62.5 / (std::pow(kTheta(0), 4) * s.accel_sigma * s.accel_sigma), 1e-9);
  EXPECT_TRUE((F.bottomRightCorner<3, 3>().isZero(0.0)));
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
