#include "rattle/local_planner/planner_nlp.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "nlp_layout.h"
#include "rattle/model/rigid_body.h"

namespace rattle {
namespace local_planner {

using namespace nlp_layout;

namespace {
constexpr double kInf = 1e19;
}  // namespace

PlannerNlp::PlannerNlp(const NlpProblem& p) : p_(p) {
  nobs_ = static_cast<int>(p_.obstacles.size());
  n_ = (p_.N + 1) * kBlock + kNf + 3 * p_.N * nobs_;
  m_ = kRowsPerStage * p_.N + kNf + 2 * p_.N * nobs_ + forceRowsPerStage(p_.force_constraint) * p_.N +
       numBoundBrakeRows();
  nnz_jac_ = jacobian(nullptr, nullptr, nullptr, nullptr);
  nnz_h_ = hessian(nullptr, 0.0, nullptr, nullptr, nullptr, nullptr);
  jac_per_stage_ = stageJacobianEntries();
  hess_per_block_ = blockHessianEntries();
  scratch_c_.resize(static_cast<size_t>(m_));
  scratch_gl_.resize(static_cast<size_t>(m_));
  scratch_gu_.resize(static_cast<size_t>(m_));
  scratch_xl_.resize(static_cast<size_t>(n_));
  scratch_xu_.resize(static_cast<size_t>(n_));
  setProblem(p);
}

bool PlannerNlp::sameLayout(const NlpProblem& p) const {
  return p.N == p_.N && static_cast<int>(p.obstacles.size()) == nobs_ && p.force_constraint == p_.force_constraint &&
         (p.terminal_brake_accel > 0.0) == (p_.terminal_brake_accel > 0.0);
}

void PlannerNlp::setProblem(const NlpProblem& p) {
  if (!sameLayout(p)) throw std::invalid_argument("PlannerNlp::setProblem: different layout");
  const size_t nodes = static_cast<size_t>(p.N + 1);
  if ((!p.clearance_per_node.empty() && p.clearance_per_node.size() != nodes) ||
      (!p.position_min_per_node.empty() && p.position_min_per_node.size() != nodes) ||
      (!p.position_max_per_node.empty() && p.position_max_per_node.size() != nodes)) {
    throw std::invalid_argument("PlannerNlp: per-node clearance and bounds need N + 1 entries (or none)");
  }
  if (p.terminal_brake_accel > 0.0 && p.terminal_brake_normal.size() != p.obstacles.size()) {
    throw std::invalid_argument("PlannerNlp: terminal braking needs one braking normal per obstacle");
  }
  p_ = p;
  forward_.assign(static_cast<size_t>(p_.N), StageForward{});  // the stage maps' data change
  inv_mass_ = 1.0 / p_.theta(0);
  for (int i = 0; i < 3; ++i) inertia_[i] = p_.theta(1 + i);
  constraintBounds(scratch_gl_.data(), scratch_gu_.data());
  variableBounds(scratch_xl_.data(), scratch_xu_.data());
}

FisherVec PlannerNlp::fisherIncrement(const double* w, int k) const {
  const FisherModel& fm = p_.fisher_model;
  FisherVec F = FisherVec::Zero();
  const double* u = w + blockIndex(k) + kU;
  const double nu = fm.nodeWeight(k + 1);
  const double* vw = w + blockIndex(k + 1) + kW;
  F(0) = fm.c_accel * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) +
         nu * fm.c_vel * (vw[0] * vw[0] + vw[1] * vw[1] + vw[2] * vw[2]);
  const double* S = w + blockIndex(k + 1) + kS;
  const double* P = w + blockIndex(k + 1) + kP;
  for (int q = 1; q < kNf; ++q) {
    int a, b;
    fisherEntry(q, &a, &b);
    double sw = 0.0, sp = 0.0;
    for (int r = 0; r < 3; ++r) {
      sw += S[3 * r + a - 1] * S[3 * r + b - 1];
      sp += P[3 * r + a - 1] * P[3 * r + b - 1];
    }
    F(q) = nu * (fm.c_omega * sw + fm.c_att * sp);
  }
  return F;
}

double PlannerNlp::objective(const double* w) const {
  double J = 0.0;
  for (int k = 0; k <= p_.N; ++k) {
    const double* blk = w + blockIndex(k);
    const auto& Q = k == p_.N ? p_.q_terminal : p_.q_stage;
    for (int i = 0; i < kNx; ++i) {
      const double e = blk[i] - p_.reference[static_cast<size_t>(k)](i);
      J += Q(i) * e * e;
    }
    if (k < p_.N) {
      for (int i = 0; i < 6; ++i) J += p_.r_input(i) * blk[kU + i] * blk[kU + i];
    }
  }
  const FisherVec f = Eigen::Map<const FisherVec>(w + fisherIndex()).cwiseProduct(p_.fisher_scale);
  return J + p_.information.evaluate(f, nullptr, nullptr);
}

void PlannerNlp::objectiveGradient(const double* w, double* g) const {
  std::fill(g, g + n_, 0.0);
  for (int k = 0; k <= p_.N; ++k) {
    const int b = blockIndex(k);
    const auto& Q = k == p_.N ? p_.q_terminal : p_.q_stage;
    for (int i = 0; i < kNx; ++i) g[b + i] = 2.0 * Q(i) * (w[b + i] - p_.reference[static_cast<size_t>(k)](i));
    if (k < p_.N) {
      for (int i = 0; i < 6; ++i) g[b + kU + i] = 2.0 * p_.r_input(i) * w[b + kU + i];
    }
  }
  const FisherVec f = Eigen::Map<const FisherVec>(w + fisherIndex()).cwiseProduct(p_.fisher_scale);
  FisherVec grad;
  p_.information.evaluate(f, &grad, nullptr);
  for (int q = 0; q < kNf; ++q) g[fisherIndex() + q] = grad(q) * p_.fisher_scale(q);
}

void PlannerNlp::constraints(const double* w, double* c) const {
  for (int k = 0; k < p_.N; ++k) {
    const int b = blockIndex(k);
    const int bn = blockIndex(k + 1);
    // The model's rk4Step (c = 0) without its mass matrix and Jacobian machinery: the same rates.
    double xn[kNx];
    rk4Rigid(w + b, w + b + kU, inv_mass_, inertia_, p_.dt, xn);
    const int row = kRowsPerStage * k;
    for (int i = 0; i < kNx; ++i) c[row + i] = w[bn + i] - xn[i];
    double z[kNz];
    double tau[3];
    for (int i = 0; i < kNz; ++i) z[i] = w[b + psiVar(i)];
    for (int i = 0; i < 3; ++i) tau[i] = w[b + psiVar(kNz + i)];
    double out[kNz];
    const size_t kk = static_cast<size_t>(k);
    rk4AttitudeInformation(z, tau, inertia_, p_.fisher_model.gain[kk].data(), p_.dt, out);
    for (int i = 0; i < kPsiRows; ++i) c[row + kRowAttitudeInfo + i] = w[bn + kS + i] - out[3 + i];
    const double a = p_.fisher_model.vel_decay[kk], bk = p_.fisher_model.vel_gain[kk];
    for (int i = 0; i < 3; ++i) {
      c[row + kRowVelocityInfo + i] =
          w[bn + kW + i] - a * w[b + kW + i] - bk * (w[bn + kVel + i] - w[b + kVel + i]);
    }
  }
  FisherVec total = FisherVec::Zero();
  for (int k = 0; k < p_.N; ++k) total += fisherIncrement(w, k);
  for (int q = 0; q < kNf; ++q) c[fisherRow() + q] = w[fisherIndex() + q] - total(q) / p_.fisher_scale(q);
  for (int k = 1; k <= p_.N; ++k) {
    const Vec3 r = Eigen::Map<const Vec3>(w + blockIndex(k) + kPos);
    const Vec3 v = Eigen::Map<const Vec3>(w + blockIndex(k) + model::kVel);
    for (int j = 0; j < nobs_; ++j) {
      const Vec3 n = Eigen::Map<const Vec3>(w + normalIndex(k, j));
      const int row = obstacleRow(k, j);
      c[row] = separationRow(k, j, n, r, v);
      c[row + 1] = n.squaredNorm();
    }
  }
  if (numBoundBrakeRows() > 0) {
    const double* bN = w + blockIndex(p_.N);
    for (int q = 0; q < kBoundBrakeRows; ++q) {
      c[boundBrakeRow() + q] = bN[kPos + q / 2] + boundBrakeTerm(q, bN[model::kVel + q / 2]).psi;
    }
  }
  if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
    for (int k = 0; k < p_.N; ++k) {
      const double* blk = w + blockIndex(k);
      worldForce(blk + kQuat, blk + kForce, c + forceRow(k));
    }
  } else if (p_.force_constraint == WorldForceConstraint::kBall) {
    for (int k = 0; k < p_.N; ++k) {
      const double* u = w + blockIndex(k) + kU;
      c[forceRow(k)] = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    }
  }
}

void PlannerNlp::variableBounds(double* lo, double* hi) const {
  std::fill(lo, lo + n_, -kInf);
  std::fill(hi, hi + n_, kInf);
  for (int k = 0; k <= p_.N; ++k) {
    const int b = blockIndex(k);
    if (k == 0) {
      for (int i = 0; i < kNx; ++i) lo[b + i] = hi[b + i] = p_.x0(i);
      for (int i = 0; i < kNinfo; ++i) lo[b + kS + i] = hi[b + kS + i] = 0.0;
    } else {
      for (int i = 0; i < 3; ++i) {
        lo[b + kPos + i] = p_.positionMinAt(k)(i);
        hi[b + kPos + i] = p_.positionMaxAt(k)(i);
        lo[b + kVel + i] = -p_.velocity_max(i);
        hi[b + kVel + i] = p_.velocity_max(i);
        lo[b + kOmega + i] = -p_.omega_max(i);
        hi[b + kOmega + i] = p_.omega_max(i);
      }
    }
    for (int i = 0; i < 3; ++i) {
      const bool last = k == p_.N;
      lo[b + kForce + i] = last ? 0.0 : -p_.force_max(i);
      hi[b + kForce + i] = last ? 0.0 : p_.force_max(i);
      lo[b + kTorque + i] = last ? 0.0 : -p_.torque_max(i);
      hi[b + kTorque + i] = last ? 0.0 : p_.torque_max(i);
    }
  }
  // The Fisher total's diagonal entries are non-negative.
  for (int q : {0, 1, 4, 6}) lo[fisherIndex() + q] = 0.0;
  for (int i = normalIndex(1, 0); i < n_; ++i) {
    lo[i] = -1.0;
    hi[i] = 1.0;
  }
}

void PlannerNlp::constraintBounds(double* lo, double* hi) const {
  const int rowO = fisherRow() + kNf;  // dynamics, sensitivities and the Fisher definition: equalities
  std::fill(lo, lo + rowO, 0.0);
  std::fill(hi, hi + rowO, 0.0);
  const int rowF = forceRow(0);
  for (int r = rowO; r < rowF; r += 2) {
    const int k = 1 + (r - rowO) / (2 * nobs_);  // rows ordered as obstacleRow(k, j)
    lo[r] = p_.clearanceAt(k);
    hi[r] = kInf;
    lo[r + 1] = -kInf;
    hi[r + 1] = 1.0;
  }
  for (int k = 0; k < p_.N; ++k) {
    const int r = forceRow(k);
    if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
      for (int i = 0; i < 3; ++i) {
        lo[r + i] = -p_.force_max_world(i);
        hi[r + i] = p_.force_max_world(i);
      }
    } else if (p_.force_constraint == WorldForceConstraint::kBall) {
      const double rad = p_.force_max_world.minCoeff();
      lo[r] = -kInf;
      hi[r] = rad * rad;
    }
  }
  if (numBoundBrakeRows() > 0) {
    const Vec3& r_min = p_.positionMinAt(p_.N);
    const Vec3& r_max = p_.positionMaxAt(p_.N);
    for (int i = 0; i < 3; ++i) {
      const int r = boundBrakeRow() + 2 * i;
      lo[r] = -kInf;
      hi[r] = std::min(r_max(i), kInf);
      lo[r + 1] = std::max(r_min(i), -kInf);
      hi[r + 1] = kInf;
    }
  }
}

double PlannerNlp::maxViolation(const double* w) const {
  // Buffers sized once in the constructor: this runs at every Ipopt iteration.
  constraints(w, scratch_c_.data());
  double v = 0.0;
  for (int i = 0; i < m_; ++i) v = std::max({v, scratch_gl_[i] - scratch_c_[i], scratch_c_[i] - scratch_gu_[i]});
  for (int i = 0; i < n_; ++i) v = std::max({v, scratch_xl_[i] - w[i], w[i] - scratch_xu_[i]});
  return v;
}

void PlannerNlp::variableScaling(double* d) const {
  // Sensitivities S_w, S_phi carry the information term's negative curvature (it rewards
  // |S|^2); scaling them up shrinks that curvature in Ipopt's scaled space, so the inertia
  // correction needs a far smaller delta_w. Measured on the ISS cold starts (S_w alone): 1 -> ~100
  // iterations, 10 -> ~70, 100 -> ~60, 1000 -> ~75 (unscaled: ~200). The velocity information
  // state w (m/s) is scaled like a velocity.
  constexpr double kSensitivityScale = 100.0;
  std::fill(d, d + n_, 1.0);
  for (int k = 0; k <= p_.N; ++k) {
    const int b = blockIndex(k);
    for (int i = 0; i < 3; ++i) {
      d[b + kVel + i] = 1.0 / p_.velocity_scale(i);
      d[b + kOmega + i] = 1.0 / p_.omega_scale(i);
      d[b + kForce + i] = 1.0 / p_.force_max(i);
      d[b + kTorque + i] = 1.0 / p_.torque_max(i);
    }
    for (int i = 0; i < kPsiRows; ++i) d[b + kS + i] = kSensitivityScale;
    for (int i = 0; i < 3; ++i) d[b + kW + i] = 1.0 / p_.velocity_scale(i);
  }
}

void PlannerNlp::constraintScaling(const double* d, double* g) const {
  std::fill(g, g + m_, 1.0);
  for (int k = 0; k < p_.N; ++k) {
    const int bn = blockIndex(k + 1);
    const int row = kRowsPerStage * k;
    for (int i = 0; i < kRowsPerStage; ++i) g[row + i] = d[bn + i];
  }
  // World force rows in units of their limit (like the force variables in units of theirs).
  for (int k = 0; k < p_.N; ++k) {
    if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
      for (int i = 0; i < 3; ++i) g[forceRow(k) + i] = 1.0 / p_.force_max_world(i);
    } else if (p_.force_constraint == WorldForceConstraint::kBall) {
      const double rad = p_.force_max_world.minCoeff();
      g[forceRow(k)] = 1.0 / (rad * rad);
    }
  }
}

}  // namespace local_planner
}  // namespace rattle
