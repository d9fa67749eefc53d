#include "rattle/tube_mpc/tube_mpc.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "rattle/model/rigid_body.h"

namespace rattle {
namespace tube_mpc {

using model::TransState;
using model::Vec3;

const char* toString(TubeUpdateStatus s) {
  switch (s) {
    case TubeUpdateStatus::kOk:
      return "ok";
    case TubeUpdateStatus::kInvalidEstimate:
      return "invalid estimate";
    case TubeUpdateStatus::kLqrFailed:
      return "LQR failed";
    case TubeUpdateStatus::kMrpiFailed:
      return "mRPI failed";
    case TubeUpdateStatus::kTightenedSetEmpty:
      return "tightened input set empty";
    case TubeUpdateStatus::kReducedCoverage:
      return "reduced coverage";
  }
  return "unknown";
}

const char* toString(StepStatus s) {
  switch (s) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kQpNotOptimal:
      return "QP iteration limit";
    case StepStatus::kNoModel:
      return "no certified tube";
    case StepStatus::kInvalidState:
      return "invalid state";
    case StepStatus::kInvalidReference:
      return "invalid reference";
  }
  return "unknown";
}

Eigen::Vector2d disturbanceHalfWidths(const TubeMpcSettings& s, double k, double force_max_N, double force_floor_N,
                                      double mass_hat_kg, double mass_sigma_kg, double* mass_low_kg) {
  const double dt = s.dt_s;
  const double m_low = std::max(mass_hat_kg - k * mass_sigma_kg, s.min_mass_kg);
  if (mass_low_kg) *mass_low_kg = m_low;
  // |1/m - 1/m_hat| over [m_low, m_hat + k sigma] is largest at m_low (1/m is convex, decreasing);
  // with m_low clamped above m_hat (min_mass > m_hat) the same expression is still an upper bound.
  const double m_high = mass_hat_kg + k * mass_sigma_kg;
  const double dinv = std::max(std::abs(1.0 / m_low - 1.0 / mass_hat_kg), std::abs(1.0 / mass_hat_kg - 1.0 / m_high));
  const Eigen::Vector2d shape(0.5 * dt * dt, dt);
  const double m_floor = std::min(m_low, mass_hat_kg);
  return dinv * force_max_N * shape + (force_floor_N / m_floor) * shape +
         Eigen::Vector2d(s.position_floor_m, s.velocity_floor_mps);
}

TubeModel buildTubeModel(const TubeMpcSettings& s, const Vec3& force_max_world, double mass_hat, double sigma) {
  TubeModel m;
  m.mass_hat_kg = mass_hat;
  m.mass_sigma_kg = sigma;
  m.dt_s = s.dt_s;
  m.horizon = s.horizon_steps;
  if (!std::isfinite(mass_hat) || !(mass_hat > 0.0) || !std::isfinite(sigma) || sigma < 0.0 ||
      !force_max_world.allFinite() || !(force_max_world.array() > 0.0).all()) {
    m.status = TubeUpdateStatus::kInvalidEstimate;
    std::ostringstream os;
    os << "mass " << mass_hat << " kg, sigma " << sigma << " kg, force limit " << force_max_world.transpose();
    m.reason = os.str();
    return m;
  }
  m.A = model::DoubleIntegrator::A(s.dt_s);
  m.B = model::DoubleIntegrator::B(mass_hat, s.dt_s);
  m.Q = Eigen::Vector2d(s.q_position, s.q_velocity).asDiagonal();
  m.P = Eigen::Vector2d(s.p_position, s.p_velocity).asDiagonal();
  m.R = s.r_force;
  const Eigen::Matrix2d Q_lqr = Eigen::Vector2d(s.lqr_q_position, s.lqr_q_velocity).asDiagonal();

  // Tube for coverage k on every axis; returns kOk or the failure (with m.reason).
  auto tubesFor = [&](double k) {
    for (int a = 0; a < 3; ++a) {
      AxisTube& t = m.axis[a];
      t.force_max_N = force_max_world(a);
      t.lqr = solveDare(m.A, m.B, Q_lqr, s.lqr_r_force);
      if (!t.lqr.ok) {
        m.reason = "DARE: spectral radius " + std::to_string(t.lqr.spectral_radius) + ", residual " +
                   std::to_string(t.lqr.residual);
        return TubeUpdateStatus::kLqrFailed;
      }
      t.w_half = disturbanceHalfWidths(s, k, t.force_max_N, s.force_floor_N(a) + s.actuator_force_bound_N(a), mass_hat,
                                       sigma, &m.mass_low_kg);
      const Eigen::Matrix2d A_K = m.A + m.B * t.lqr.K;
      t.mrpi = computeMrpiBox<2>(A_K, t.w_half, s.mrpi_epsilon, t.lqr.K);
      if (!t.mrpi.ok()) {
        m.reason = std::string("axis ") + "xyz"[a] + ": " + toString(t.mrpi.status);
        return TubeUpdateStatus::kMrpiFailed;
      }
      t.tightening_N = t.mrpi.input_support;
      t.tightened_force_max_N = t.force_max_N - t.tightening_N;
      if (!(t.tightened_force_max_N > s.min_nominal_force_fraction * t.force_max_N)) {
        std::ostringstream os;
        os << "axis "
           << "xyz"[a] << ": h_Z(K') = " << t.tightening_N << " N leaves less than " << s.min_nominal_force_fraction
           << " of F_max = " << t.force_max_N << " N (m_hat " << mass_hat << " kg, sigma " << sigma << " kg, k " << k
           << ")";
        m.reason = os.str();
        return TubeUpdateStatus::kTightenedSetEmpty;
      }
    }
    m.coverage_sigma = k;
    return TubeUpdateStatus::kOk;
  };
  TubeUpdateStatus st = tubesFor(s.sigma_multiplier);
  if (st == TubeUpdateStatus::kTightenedSetEmpty && s.allow_reduced_coverage && sigma > 0.0) {
    const std::string full_reason = m.reason;
    // Tightening grows monotonically with k: bisect for the largest feasible k'.
    double lo = 0.0, hi = s.sigma_multiplier;
    if (tubesFor(lo) != TubeUpdateStatus::kOk) {
      m.status = TubeUpdateStatus::kTightenedSetEmpty;
      m.reason = full_reason + "; infeasible even without mass uncertainty";
      return m;
    }
    while (hi - lo > 1e-3 * s.sigma_multiplier) {
      const double mid = 0.5 * (lo + hi);
      (tubesFor(mid) == TubeUpdateStatus::kOk ? lo : hi) = mid;
    }
    tubesFor(lo);
    std::ostringstream os;
    os << "W covers m_hat +- " << lo << " sigma only (requested " << s.sigma_multiplier << "): " << full_reason;
    m.reason = os.str();
    st = TubeUpdateStatus::kReducedCoverage;
  }
  if (st != TubeUpdateStatus::kOk && st != TubeUpdateStatus::kReducedCoverage) {
    m.status = st;
    return m;
  }
  for (auto& t : m.axis) t.polygon = mrpiPolygon(t.mrpi);

  // Condensed Hessian: z_k = A^k z0 + sum_{j<k} A^{k-1-j} B v_j, H = Su' Qbar Su + R I.
  const int N = s.horizon_steps;
  Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxHorizon> Su_k(2, N);  // row block k of Su
  Su_k.setZero();
  m.H = MatN::Zero(N, N);
  for (int k = 1; k <= N; ++k) {
    // Row block k: column j < k is A^{k-1-j} B; from block k-1: multiply by A, add B in column k-1.
    Su_k = m.A * Su_k;
    Su_k.col(k - 1) = m.B;
    const Eigen::Matrix2d& W = (k == N) ? m.P : m.Q;
    m.H.noalias() += Su_k.transpose() * W * Su_k;
  }
  m.H.diagonal().array() += m.R;
  m.status = st;
  return m;
}

Reference Reference::hold(const Vec3& p, int horizon) {
  Reference r;
  r.horizon = horizon;
  r.x_world.setZero();
  r.force_world.setZero();
  for (int k = 0; k <= horizon; ++k) r.x_world.col(k).head<3>() = p;
  return r;
}

void axisGradient(const TubeModel& m, int axis, const Eigen::Vector2d& z0, const Reference& ref, VecN* g) {
  const int N = m.horizon;
  g->resize(N);
  // Free response d_k = A^k z0 - r_k; adjoint mu_N = P d_N, mu_k = Q d_k + A' mu_{k+1};
  // g_j = B' mu_{j+1} - R F^ref_j.
  Eigen::Matrix<double, 2, kMaxHorizon + 1> d;
  Eigen::Vector2d zf = z0;
  for (int k = 1; k <= N; ++k) {
    zf = m.A * zf;
    d.col(k) = zf - Eigen::Vector2d(ref.x_world(axis, k), ref.x_world(axis + 3, k));
  }
  Eigen::Vector2d mu = m.P * d.col(N);
  for (int j = N - 1; j >= 0; --j) {
    (*g)(j) = m.B.dot(mu) - m.R * ref.force_world(axis, j);
    if (j >= 1) mu = m.Q * d.col(j) + m.A.transpose() * mu;
  }
}

double axisCost(const TubeModel& m, int axis, const Eigen::Vector2d& z0, const Reference& ref, const VecN& v) {
  const int N = m.horizon;
  Eigen::Vector2d z = z0;
  double J = 0.0;
  for (int k = 0; k < N; ++k) {
    const double dv = v(k) - ref.force_world(axis, k);
    J += m.R * dv * dv;
    z = m.A * z + m.B * v(k);
    const Eigen::Vector2d e = z - Eigen::Vector2d(ref.x_world(axis, k + 1), ref.x_world(axis + 3, k + 1));
    J += e.dot((k + 1 == N ? m.P : m.Q) * e);
  }
  return J;
}

TubeMpc::TubeMpc(const TubeMpcSettings& settings, const Vec3& force_max_world)
    : settings_(settings), force_max_world_(force_max_world) {
  for (auto& w : warm_) w = VecN::Zero(settings_.horizon_steps);
}

bool TubeMpc::offerEstimate(double t_s, double mass_hat, double var) {
  if (!has_model_ || t_s - last_update_t_ >= settings_.tube_min_update_period_s) {
    applyEstimate(t_s, mass_hat, var);
    return true;
  }
  pending_ = true;
  pending_mass_ = mass_hat;
  pending_var_ = var;
  return false;
}

TubeUpdateStatus TubeMpc::applyEstimate(double t_s, double mass_hat, double var) {
  pending_ = false;
  const double sigma = var >= 0.0 ? std::sqrt(var) : std::nan("");
  TubeModel m = buildTubeModel(settings_, force_max_world_, mass_hat, sigma);
  last_update_status_ = m.status;
  last_update_reason_ = m.reason;
  last_update_t_ = t_s;
  if (!m.ok()) return m.status;
  model_ = std::move(m);
  has_model_ = true;
  ++tube_updates_;
  // The shifted warm start stays feasible only if it fits the new box; step() clamps it.
  return TubeUpdateStatus::kOk;
}

void TubeMpc::resetNominal() {
  have_nominal_ = false;
  have_warm_ = false;
}

StepResult TubeMpc::step(double t_s, const TransState& x, const Reference& ref) {
  StepResult out;
  if (pending_ && t_s - last_update_t_ >= settings_.tube_min_update_period_s) {
    applyEstimate(t_s, pending_mass_, pending_var_);
  }
  if (!x.allFinite()) {
    out.status = StepStatus::kInvalidState;
    return out;
  }
  if (!has_model_) {
    out.status = StepStatus::kNoModel;
    return out;
  }
  const TubeModel& m = model_;
  const int N = m.horizon;
  out.horizon = N;
  if (ref.horizon != N || !ref.x_world.leftCols(N + 1).allFinite() || !ref.force_world.leftCols(N).allFinite()) {
    out.status = StepStatus::kInvalidReference;
    return out;
  }

  TransState z0 = have_nominal_ ? z_next_ : x;
  out.status = StepStatus::kOk;
  VecN g, lb, ub;
  for (int a = 0; a < 3; ++a) {
    const AxisTube& t = m.axis[a];
    Eigen::Vector2d e(x(a) - z0(a), x(a + 3) - z0(a + 3));
    const double gauge = t.polygon.gauge(e);
    if (gauge > 1.0) {
      e /= gauge;
      z0(a) = x(a) - e(0);
      z0(a + 3) = x(a + 3) - e(1);
      out.recentred[a] = true;
      ++recentre_count_;
    }
    axisGradient(m, a, Eigen::Vector2d(z0(a), z0(a + 3)), ref, &g);
    lb.setConstant(N, -t.tightened_force_max_N);
    ub.setConstant(N, t.tightened_force_max_N);
    VecN& v = warm_[a];
    if (have_warm_ && v.size() == N) {
      for (int k = 0; k + 1 < N; ++k) v(k) = v(k + 1);  // shift: v_{N-1} repeated
    } else {
      // Cold start: the unconstrained minimiser, clamped by the solver.
      v = -m.H.llt().solve(g);
    }
    const QpResult qp = solveBoxQp(m.H, g, lb, ub, v, settings_.qp_max_iterations);
    out.qp_iterations += qp.iterations;
    out.qp_kkt_error = std::max(out.qp_kkt_error, qp.kkt_error);
    if (qp.status == QpStatus::kInvalidInput) {
      out.status = StepStatus::kInvalidReference;
      out.force_world.setZero();
      have_warm_ = false;
      return out;
    }
    if (qp.status == QpStatus::kMaxIterations) out.status = StepStatus::kQpNotOptimal;

    const double u_anc = t.lqr.K.dot(e);
    out.v_world(a) = v(0);
    out.u_anc_world(a) = u_anc;
    // |v| <= F_max - h_Z(K') and e in Z give |u| <= F_max; the clamp only absorbs rounding.
    out.force_world(a) = std::min(t.force_max_N, std::max(-t.force_max_N, v(0) + u_anc));
    out.error_world(a) = e(0);
    out.error_world(a + 3) = e(1);

    Eigen::Vector2d z(z0(a), z0(a + 3));
    out.nominal_world(a, 0) = z(0);
    out.nominal_world(a + 3, 0) = z(1);
    for (int k = 0; k < N; ++k) {
      z = m.A * z + m.B * v(k);
      out.nominal_world(a, k + 1) = z(0);
      out.nominal_world(a + 3, k + 1) = z(1);
    }
    z_next_(a) = out.nominal_world(a, 1);
    z_next_(a + 3) = out.nominal_world(a + 3, 1);
  }
  out.z0_world = z0;
  have_nominal_ = true;
  have_warm_ = true;
  return out;
}

}  // namespace tube_mpc
}  // namespace rattle
