#include "rattle/local_planner/information.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "rattle/local_planner/stage_model.h"

namespace rattle {
namespace local_planner {

Mat4 unpackFisher(const FisherVec& f) {
  Mat4 F = Mat4::Zero();
  for (int p = 0; p < kNf; ++p) {
    int a, b;
    fisherEntry(p, &a, &b);
    F(a, b) = f(p);
    F(b, a) = f(p);
  }
  return F;
}

FisherVec packFisher(const Mat4& F) {
  FisherVec f;
  for (int p = 0; p < kNf; ++p) {
    int a, b;
    fisherEntry(p, &a, &b);
    f(p) = F(a, b);
  }
  return f;
}

FisherModel FisherModel::make(const model::MeasurementModel& mm, const Theta& theta, double dt, int steps,
                              double motion_tracked_s) {
  mm.validate();
  FisherModel fm;
  fm.steps = steps;
  const double ns = dt * mm.rate_hz;
  const double m = theta(0);
  fm.c_accel = ns * mm.accelWeight() / std::pow(m, 4);
  fm.c_vel = ns * mm.velocityWeight() / (m * m);
  fm.c_omega = ns * mm.omegaWeight();
  fm.c_att = ns * mm.attitudeWeight();
  const std::vector<model::MeasurementModel::Gains> g = mm.motionFilterGains(theta, motion_tracked_s, dt, steps);
  fm.gain.resize(static_cast<size_t>(steps));
  fm.vel_decay.resize(static_cast<size_t>(steps));
  fm.vel_gain.resize(static_cast<size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    const size_t kk = static_cast<size_t>(k);
    fm.gain[kk] = g[kk].attitude;
    const double x = g[kk].velocity * dt;
    fm.vel_decay[kk] = std::exp(-x);
    fm.vel_gain[kk] = x > 1e-12 ? -std::expm1(-x) / x : 1.0;
  }
  return fm;
}

InfoState informationStep(const FisherModel& fm, int k, const State& xk, const State& xk1, const model::Input& uk,
                          const Theta& theta, double dt, const InfoState& ik) {
  const double inertia[3] = {theta(1), theta(2), theta(3)};
  double z[kNz], out[kNz];
  for (int i = 0; i < 3; ++i) z[i] = xk(model::kOmega + i);
  for (int i = 0; i < 18; ++i) z[3 + i] = ik(i);
  const double tau[3] = {uk(3), uk(4), uk(5)};
  const size_t kk = static_cast<size_t>(k);
  rk4AttitudeInformation(z, tau, inertia, fm.gain[kk].data(), dt, out);
  InfoState next;
  for (int i = 0; i < 18; ++i) next(i) = out[3 + i];
  next.tail<3>() = fm.vel_decay[kk] * ik.tail<3>() +
                   fm.vel_gain[kk] * (xk1.segment<3>(model::kVel) - xk.segment<3>(model::kVel));
  return next;
}

Mat4 planFisher(const std::vector<model::State>& x, const std::vector<model::Input>& u, const Theta& theta,
                double dt, const FisherModel& fm) {
  Mat4 F = Mat4::Zero();
  const size_t n = std::min({u.size(), x.empty() ? size_t{0} : x.size() - 1, static_cast<size_t>(fm.steps)});
  InfoState z = InfoState::Zero();
  for (size_t k = 0; k < n; ++k) {
    F(0, 0) += fm.c_accel * u[k].head<3>().squaredNorm();
    z = informationStep(fm, static_cast<int>(k), x[k], x[k + 1], u[k], theta, dt, z);
    const double nu = fm.nodeWeight(static_cast<int>(k) + 1);
    Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Sw(z.data()), Sp(z.data() + 9);
    F(0, 0) += nu * fm.c_vel * z.tail<3>().squaredNorm();
    F.bottomRightCorner<3, 3>() += nu * (fm.c_omega * Sw.transpose() * Sw + fm.c_att * Sp.transpose() * Sp);
  }
  return F;
}

InformationCost InformationCost::make(const LocalPlannerSettings& s, const Mat4& covariance, const Theta& gamma) {
  InformationCost c;
  c.gamma = gamma;
  if (s.fisher_variant == FisherVariant::kPriorAware) {
    c.base = covariance.inverse();
    c.base = 0.5 * (c.base + c.base.transpose());
  } else {
    c.base = s.plain_regularisation.asDiagonal();
  }
  return c;
}

double InformationCost::evaluate(const FisherVec& f, FisherVec* grad, FisherHess* hess) const {
  const Mat4 M = base + unpackFisher(f);
  Eigen::LLT<Mat4> llt(M);
  if (llt.info() != Eigen::Success) {
    if (grad) grad->setZero();
    if (hess) hess->setZero();
    return std::numeric_limits<double>::infinity();
  }
  const Mat4 Minv = llt.solve(Mat4::Identity());
  const double value = gamma.dot(Minv.diagonal());
  if (grad == nullptr && hess == nullptr) return value;
  const Mat4 W = Minv * gamma.asDiagonal() * Minv;
  if (grad) {
    for (int p = 0; p < kNf; ++p) {
      int a, b;
      fisherEntry(p, &a, &b);
      (*grad)(p) = a == b ? -W(a, a) : -2.0 * W(a, b);
    }
  }
  if (hess) {
    // tr(W E_p Minv E_q) with E = e_a e_b^T (+ e_b e_a^T): sum over the (one or two) terms.
    for (int p = 0; p < kNf; ++p) {
      int a, b;
      fisherEntry(p, &a, &b);
      for (int q = 0; q <= p; ++q) {
        int c, d;
        fisherEntry(q, &c, &d);
        // tr(W e_i e_j^T Minv e_k e_l^T) = W(l, i) Minv(j, k)
        auto term = [&](int i, int j, int k, int l) { return W(l, i) * Minv(j, k); };
        double t = 0.0;
        const int pi[2][2] = {{a, b}, {b, a}};
        const int qi[2][2] = {{c, d}, {d, c}};
        const int np = a == b ? 1 : 2;
        const int nq = c == d ? 1 : 2;
        for (int s1 = 0; s1 < np; ++s1) {
          for (int s2 = 0; s2 < nq; ++s2) t += term(pi[s1][0], pi[s1][1], qi[s2][0], qi[s2][1]);
        }
        (*hess)(p, q) = 2.0 * t;
        (*hess)(q, p) = 2.0 * t;
      }
    }
  }
  return value;
}

Theta InformationCost::termDiagonal(const FisherVec& f) const {
  const Mat4 M = base + unpackFisher(f);
  Eigen::LLT<Mat4> llt(M);
  if (llt.info() != Eigen::Success) return Theta::Constant(std::numeric_limits<double>::infinity());
  return llt.solve(Mat4::Identity()).diagonal();
}

}  // namespace local_planner
}  // namespace rattle
