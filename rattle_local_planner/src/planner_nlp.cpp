#include "rattle/local_planner/planner_nlp.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <coin/IpIpoptCalculatedQuantities.hpp>
#include <coin/IpIpoptData.hpp>

#include "rattle/local_planner/dual.h"
#include "rattle/local_planner/stage_model.h"
#include "rattle/model/rigid_body.h"

namespace rattle {
namespace local_planner {

namespace {

constexpr double kInf = 1e19;
constexpr int kRowsPerStage = PlannerNlp::kRowsPerStage;
constexpr int kU = PlannerNlp::kU;
// Active (nonlinear) variables of the rigid-body step inside a block: q, omega, F, tau.
constexpr int kPhiMap[13] = {6, 7, 8, 9, 10, 11, 12, kU, kU + 1, kU + 2, kU + 3, kU + 4, kU + 5};
// Variables of the attitude information step inside a block: omega, S_w, S_phi (consecutive), tau.
constexpr int kPsiN = kNz + 3;
constexpr int kPsiRows = kNz - 3;  // S_w and S_phi rows
inline int psiVar(int i) { return i < kNz ? 10 + i : kU + 3 + (i - kNz); }
// (omega, tau): the variables Psi is nonlinear in.
constexpr int kZMap[6] = {10, 11, 12, kU + 3, kU + 4, kU + 5};

template <bool kSecond>
void sensitivityStep(const double* block, const double* inertia, const double* gain, double dt,
                     Dual<kPsiN, kSecond>* out) {
  using D = Dual<kPsiN, kSecond>;
  D z[kNz];
  D tau[3];
  for (int i = 0; i < kNz; ++i) z[i] = D::variable(block[psiVar(i)], i);
  for (int i = 0; i < 3; ++i) tau[i] = D::variable(block[psiVar(kNz + i)], kNz + i);
  rk4AttitudeInformation(z, tau, inertia, gain, dt, out);
}

// Structural nonzeros of the Hessian inside one block (lower and upper), built once.
struct BlockPattern {
  bool nz[PlannerNlp::kBlock][PlannerNlp::kBlock];
  BlockPattern() {
    constexpr int B = PlannerNlp::kBlock;
    for (int a = 0; a < B; ++a)
      for (int c = 0; c < B; ++c) nz[a][c] = a == c;
    auto mark = [this](int a, int c) { nz[a][c] = nz[c][a] = true; };
    for (int a : kPhiMap)
      for (int c : kPhiMap) mark(a, c);
    for (int a : kZMap) {
      for (int c : kZMap) mark(a, c);
      for (int i = 0; i < kPsiRows; ++i) mark(PlannerNlp::kS + i, a);
    }
    for (int r = 0; r < 3; ++r)
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) {
          mark(PlannerNlp::kS + 3 * r + a, PlannerNlp::kS + 3 * r + c);
          mark(PlannerNlp::kP + 3 * r + a, PlannerNlp::kP + 3 * r + c);
        }
  }
};
const BlockPattern& blockPattern() {
  static const BlockPattern p;
  return p;
}

// World force of stage block `block`: variables q (block 6..9) then F (block kU..kU+2).
template <bool kSecond>
void worldForceStep(const double* block, Dual<7, kSecond>* out) {
  using D = Dual<7, kSecond>;
  D q[4], f[3];
  for (int i = 0; i < 4; ++i) q[i] = D::variable(block[6 + i], i);
  for (int i = 0; i < 3; ++i) f[i] = D::variable(block[PlannerNlp::kU + i], 4 + i);
  worldForce(q, f, out);
}
constexpr int kWorldForceMap[7] = {6, 7, 8, 9, PlannerNlp::kU, PlannerNlp::kU + 1, PlannerNlp::kU + 2};

}  // namespace

PlannerNlp::PlannerNlp(const NlpProblem& p) : p_(p) {
  nobs_ = static_cast<int>(p_.obstacles.size());
  n_ = (p_.N + 1) * kBlock + kNf + 3 * p_.N * nobs_;
  m_ = kRowsPerStage * p_.N + kNf + 2 * p_.N * nobs_ + forceRowsPerStage(p_.force_constraint) * p_.N;
  nnz_jac_ = jacobian(nullptr, nullptr, nullptr, nullptr);
  nnz_h_ = hessian(nullptr, 0.0, nullptr, nullptr, nullptr, nullptr);
  scratch_c_.resize(static_cast<size_t>(m_));
  scratch_gl_.resize(static_cast<size_t>(m_));
  scratch_gu_.resize(static_cast<size_t>(m_));
  scratch_xl_.resize(static_cast<size_t>(n_));
  scratch_xu_.resize(static_cast<size_t>(n_));
  setProblem(p);
}

bool PlannerNlp::sameLayout(const NlpProblem& p) const {
  return p.N == p_.N && static_cast<int>(p.obstacles.size()) == nobs_ && p.force_constraint == p_.force_constraint;
}

void PlannerNlp::setProblem(const NlpProblem& p) {
  if (!sameLayout(p)) throw std::invalid_argument("PlannerNlp::setProblem: different layout");
  const size_t nodes = static_cast<size_t>(p.N + 1);
  if ((!p.clearance_per_node.empty() && p.clearance_per_node.size() != nodes) ||
      (!p.position_min_per_node.empty() && p.position_min_per_node.size() != nodes) ||
      (!p.position_max_per_node.empty() && p.position_max_per_node.size() != nodes)) {
    throw std::invalid_argument("PlannerNlp: per-node clearance and bounds need N + 1 entries (or none)");
  }
  p_ = p;
  inv_mass_ = 1.0 / p_.theta(0);
  for (int i = 0; i < 3; ++i) inertia_[i] = p_.theta(1 + i);
  constraintBounds(scratch_gl_.data(), scratch_gu_.data());
  variableBounds(scratch_xl_.data(), scratch_xu_.data());
  start = Eigen::VectorXd::Zero(n_);
  start_has_multipliers = false;
  outcome = Outcome();
  have_last_jac_w_ = false;
  deadline = std::chrono::steady_clock::time_point::max();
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
    for (int i = 0; i < 13; ++i) {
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
    for (int i = 0; i < 13; ++i) g[b + i] = 2.0 * Q(i) * (w[b + i] - p_.reference[static_cast<size_t>(k)](i));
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
    const State x = Eigen::Map<const State>(w + b);
    const model::Input u = Eigen::Map<const model::Input>(w + b + kU);
    const State xn = model::rk4Step(x, u, p_.theta, p_.dt);
    const int row = kRowsPerStage * k;
    for (int i = 0; i < 13; ++i) c[row + i] = w[bn + i] - xn(i);
    double z[kNz];
    double tau[3];
    for (int i = 0; i < kNz; ++i) z[i] = w[b + psiVar(i)];
    for (int i = 0; i < 3; ++i) tau[i] = w[b + psiVar(kNz + i)];
    double out[kNz];
    const size_t kk = static_cast<size_t>(k);
    rk4AttitudeInformation(z, tau, inertia_, p_.fisher_model.gain[kk].data(), p_.dt, out);
    for (int i = 0; i < kPsiRows; ++i) c[row + 13 + i] = w[bn + kS + i] - out[3 + i];
    const double a = p_.fisher_model.vel_decay[kk], bk = p_.fisher_model.vel_gain[kk];
    for (int i = 0; i < 3; ++i) {
      c[row + 13 + kPsiRows + i] = w[bn + kW + i] - a * w[b + kW + i] - bk * (w[bn + 3 + i] - w[b + 3 + i]);
    }
  }
  FisherVec total = FisherVec::Zero();
  for (int k = 0; k < p_.N; ++k) total += fisherIncrement(w, k);
  for (int q = 0; q < kNf; ++q) c[fisherRow() + q] = w[fisherIndex() + q] - total(q) / p_.fisher_scale(q);
  for (int k = 1; k <= p_.N; ++k) {
    const Vec3 r = Eigen::Map<const Vec3>(w + blockIndex(k));
    for (int j = 0; j < nobs_; ++j) {
      const auto& ob = p_.obstacles[static_cast<size_t>(j)];
      const Vec3 n = Eigen::Map<const Vec3>(w + normalIndex(k, j));
      const int row = obstacleRow(k, j);
      const double s = std::sqrt(n.dot(ob.shape * n) + p_.support_epsilon * p_.support_epsilon);
      c[row] = n.dot(r - ob.center_world) - s;
      c[row + 1] = n.squaredNorm();
    }
  }
  if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
    for (int k = 0; k < p_.N; ++k) {
      const double* blk = w + blockIndex(k);
      worldForce(blk + 6, blk + kU, c + forceRow(k));
    }
  } else if (p_.force_constraint == WorldForceConstraint::kBall) {
    for (int k = 0; k < p_.N; ++k) {
      const double* u = w + blockIndex(k) + kU;
      c[forceRow(k)] = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    }
  }
}

int PlannerNlp::jacobian(const double* w, int* rows, int* cols, double* values) const {
  int idx = 0;
  auto put = [&](int r, int c, double v) {
    if (values != nullptr) {
      values[idx] = v;
    } else if (rows != nullptr) {
      rows[idx] = r;
      cols[idx] = c;
    }
    ++idx;
  };
  model::StateJac A = model::StateJac::Zero();
  model::InputJac B = model::InputJac::Zero();
  Dual<kPsiN, false> out[kNz];
  for (int k = 0; k < p_.N; ++k) {
    const int b = blockIndex(k);
    const int bn = blockIndex(k + 1);
    const int row = kRowsPerStage * k;
    if (values != nullptr) {
      const State x = Eigen::Map<const State>(w + b);
      const model::Input u = Eigen::Map<const model::Input>(w + b + kU);
      model::rk4Step(x, u, p_.theta, p_.dt, Vec3::Zero(), &A, &B, nullptr);
      sensitivityStep<false>(w + b, inertia_, p_.fisher_model.gain[static_cast<size_t>(k)].data(), p_.dt, out);
    }
    for (int i = 0; i < 13; ++i) {
      put(row + i, bn + i, 1.0);
      for (int j = 0; j < 13; ++j) put(row + i, b + j, -A(i, j));
      for (int j = 0; j < 6; ++j) put(row + i, b + kU + j, -B(i, j));
    }
    for (int i = 0; i < kPsiRows; ++i) {
      const int r = row + 13 + i;
      const auto& g = out[3 + i].g;
      put(r, bn + kS + i, 1.0);
      for (int j = 0; j < kPsiN; ++j) put(r, b + psiVar(j), -g(j));
    }
    const double a = p_.fisher_model.vel_decay[static_cast<size_t>(k)];
    const double bk = p_.fisher_model.vel_gain[static_cast<size_t>(k)];
    for (int i = 0; i < 3; ++i) {
      const int r = row + 13 + kPsiRows + i;
      put(r, bn + kW + i, 1.0);
      put(r, b + kW + i, -a);
      put(r, bn + 3 + i, -bk);
      put(r, b + 3 + i, bk);
    }
  }
  // Fisher definition rows: f_q - sum_k dF_k,q / s_q (dense border).
  const int rf = fisherRow();
  const int fi = fisherIndex();
  put(rf, fi, 1.0);
  const FisherModel& fm = p_.fisher_model;
  for (int k = 0; k < p_.N; ++k) {
    const int b = blockIndex(k);
    for (int j = 0; j < 3; ++j) {
      put(rf, b + kU + j, values ? -2.0 * fm.c_accel * w[b + kU + j] / p_.fisher_scale(0) : 0.0);
    }
  }
  for (int k = 1; k <= p_.N; ++k) {
    const int b = blockIndex(k);
    const double c = fm.nodeWeight(k) * fm.c_vel / p_.fisher_scale(0);
    for (int j = 0; j < 3; ++j) put(rf, b + kW + j, values ? -2.0 * c * w[b + kW + j] : 0.0);
  }
  for (int q = 1; q < kNf; ++q) {
    int a, bb;
    fisherEntry(q, &a, &bb);
    const int ia = a - 1;
    const int ib = bb - 1;
    put(rf + q, fi + q, 1.0);
    for (int k = 1; k <= p_.N; ++k) {
      for (int ch = 0; ch < 2; ++ch) {  // S_w, S_phi
        const int s0 = blockIndex(k) + (ch == 0 ? kS : kP);
        const double c = fm.nodeWeight(k) * (ch == 0 ? fm.c_omega : fm.c_att) / p_.fisher_scale(q);
        for (int r = 0; r < 3; ++r) {
          if (ia == ib) {
            put(rf + q, s0 + 3 * r + ia, values ? -2.0 * c * w[s0 + 3 * r + ia] : 0.0);
          } else {
            put(rf + q, s0 + 3 * r + ia, values ? -c * w[s0 + 3 * r + ib] : 0.0);
            put(rf + q, s0 + 3 * r + ib, values ? -c * w[s0 + 3 * r + ia] : 0.0);
          }
        }
      }
    }
  }
  for (int k = 1; k <= p_.N; ++k) {
    const int pb = blockIndex(k);
    for (int j = 0; j < nobs_; ++j) {
      const int ni = normalIndex(k, j);
      const int row = obstacleRow(k, j);
      Vec3 n = Vec3::Zero(), d = Vec3::Zero(), Qn = Vec3::Zero();
      double s = 1.0;
      if (values != nullptr) {
        const auto& ob = p_.obstacles[static_cast<size_t>(j)];
        n = Eigen::Map<const Vec3>(w + ni);
        d = Eigen::Map<const Vec3>(w + pb) - ob.center_world;
        Qn = ob.shape * n;
        s = std::sqrt(n.dot(Qn) + p_.support_epsilon * p_.support_epsilon);
      }
      for (int i = 0; i < 3; ++i) put(row, pb + i, n(i));
      for (int i = 0; i < 3; ++i) put(row, ni + i, d(i) - Qn(i) / s);
      for (int i = 0; i < 3; ++i) put(row + 1, ni + i, 2.0 * n(i));
    }
  }
  if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
    Dual<7, false> fw[3];
    for (int k = 0; k < p_.N; ++k) {
      const int b = blockIndex(k);
      if (values != nullptr) worldForceStep<false>(w + b, fw);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 7; ++j) put(forceRow(k) + i, b + kWorldForceMap[j], values ? fw[i].g(j) : 0.0);
    }
  } else if (p_.force_constraint == WorldForceConstraint::kBall) {
    for (int k = 0; k < p_.N; ++k) {
      const int b = blockIndex(k);
      for (int j = 0; j < 3; ++j) put(forceRow(k), b + kU + j, values ? 2.0 * w[b + kU + j] : 0.0);
    }
  }
  return idx;
}

int PlannerNlp::hessian(const double* w, double sigma, const double* lambda, int* rows, int* cols,
                        double* values) const {
  int idx = 0;
  auto put = [&](int r, int c, double v) {
    if (values != nullptr) {
      values[idx] = v;
    } else if (rows != nullptr) {
      rows[idx] = r;
      cols[idx] = c;
    }
    ++idx;
  };
  constexpr int kStage = kBlock;  // x, S, u
  Eigen::Matrix<double, kStage, kStage> H;
  for (int k = 0; k <= p_.N; ++k) {
    const int b = blockIndex(k);
    if (values != nullptr) {
      H.setZero();
      const auto& Q = k == p_.N ? p_.q_terminal : p_.q_stage;
      for (int i = 0; i < 13; ++i) H(i, i) += sigma * 2.0 * Q(i);
      if (k < p_.N) {
        for (int i = 0; i < 6; ++i) H(kU + i, kU + i) += sigma * 2.0 * p_.r_input(i);
        const int row = kRowsPerStage * k;
        // Rigid-body step: Hessian of -lambda^T Phi as the forward derivative of its reverse-mode gradient.
        using D1 = Dual<13, false>;
        D1 xd[13], ud[6], xb[13], ub[6];
        double mlam[13];
        for (int i = 0; i < 6; ++i) xd[i] = D1(w[b + i]);
        for (int i = 6; i < 13; ++i) xd[i] = D1::variable(w[b + i], i - 6);
        for (int i = 0; i < 6; ++i) ud[i] = D1::variable(w[b + kU + i], 7 + i);
        for (int i = 0; i < 13; ++i) mlam[i] = -lambda[row + i];
        rk4RigidVjp(xd, ud, inv_mass_, inertia_, p_.dt, mlam, xb, ub);
        for (int a = 0; a < 13; ++a) {
          const auto& g = a < 7 ? xb[6 + a].g : ub[a - 7].g;
          for (int c = 0; c < 13; ++c) H(kPhiMap[a], kPhiMap[c]) += g(c);
        }
        // Attitude information step Psi(z, S), z = (omega, tau), affine in S = (S_w, S_phi): the
        // Hessian of -lambda_S^T Psi as the forward derivative (seeded on z) of its reverse-mode
        // gradient. The gradient's z part gives the (z, z) block, its S part the mixed (S, z)
        // block; the (S, S) block is zero. (The velocity information rows are linear.)
        using D6f = Dual<6, false>;
        D6f zz[kNz], tz[3], zb[kNz], tb[3];
        for (int i = 0; i < 3; ++i) {
          zz[i] = D6f::variable(w[b + 10 + i], i);
          tz[i] = D6f::variable(w[b + kU + 3 + i], 3 + i);
        }
        for (int i = 0; i < kPsiRows; ++i) zz[3 + i] = D6f(w[b + kS + i]);
        double ml[kNz] = {0.0, 0.0, 0.0};
        for (int i = 0; i < kPsiRows; ++i) ml[3 + i] = -lambda[row + 13 + i];
        rk4AttitudeInformationVjp(zz, tz, inertia_, p_.fisher_model.gain[static_cast<size_t>(k)].data(), p_.dt, ml,
                                  zb, tb);
        for (int a = 0; a < 6; ++a) {
          const auto& g = a < 3 ? zb[a].g : tb[a - 3].g;
          for (int c = 0; c < 6; ++c) H(kZMap[a], kZMap[c]) += g(c);
        }
        for (int i = 0; i < kPsiRows; ++i) {
          for (int a = 0; a < 6; ++a) {
            H(kS + i, kZMap[a]) += zb[3 + i].g(a);
            H(kZMap[a], kS + i) += zb[3 + i].g(a);
          }
        }
        // Mass information definition: accelerometer.
        const double cm = -lambda[fisherRow()] / p_.fisher_scale(0) * 2.0 * p_.fisher_model.c_accel;
        for (int i = 0; i < 3; ++i) H(kU + i, kU + i) += cm;
        // Executable world force rows (inside the block's (q, F) entries, already in the structure).
        if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
          Dual<7, true> fw[3];
          worldForceStep<true>(w + b, fw);
          const double* lf = lambda + forceRow(k);
          const Eigen::Matrix<double, 7, 7> Hf = lf[0] * fw[0].h + lf[1] * fw[1].h + lf[2] * fw[2].h;
          for (int a = 0; a < 7; ++a)
            for (int c = 0; c < 7; ++c) H(kWorldForceMap[a], kWorldForceMap[c]) += Hf(a, c);
        } else if (p_.force_constraint == WorldForceConstraint::kBall) {
          for (int i = 0; i < 3; ++i) H(kU + i, kU + i) += 2.0 * lambda[forceRow(k)];
        }
      }
      if (k >= 1) {
        const FisherModel& fm = p_.fisher_model;
        const double nu = fm.nodeWeight(k);
        // Mass information definition: velocity.
        const double cv = -lambda[fisherRow()] / p_.fisher_scale(0) * 2.0 * nu * fm.c_vel;
        for (int i = 0; i < 3; ++i) H(kW + i, kW + i) += cv;
        for (int q = 1; q < kNf; ++q) {
          int a, bb;
          fisherEntry(q, &a, &bb);
          const int ia = a - 1;
          const int ib = bb - 1;
          for (int ch = 0; ch < 2; ++ch) {  // S_w, S_phi
            const int s0 = ch == 0 ? kS : kP;
            const double coef = -lambda[fisherRow() + q] / p_.fisher_scale(q) * nu * (ch == 0 ? fm.c_omega : fm.c_att);
            for (int r = 0; r < 3; ++r) {
              const int i1 = s0 + 3 * r + ia;
              const int i2 = s0 + 3 * r + ib;
              if (ia == ib) {
                H(i1, i1) += 2.0 * coef;
              } else {
                H(i1, i2) += coef;
                H(i2, i1) += coef;
              }
            }
          }
        }
      }
    }
    // The structural nonzeros (BlockPattern) plus the whole (q, omega, information, u) square of
    // the block: with the exact pattern alone MUMPS orders the KKT system worse (measured on the
    // bench: cold 1180 ms / warm 200 ms median against 407 / 68 ms with this pattern; the whole
    // block dense: 552 / 92 ms).
    const BlockPattern& pat = blockPattern();
    for (int a = 0; a < kStage; ++a) {
      for (int c = 0; c <= a; ++c) {
        if (pat.nz[a][c] || (a >= 6 && c >= 6)) put(b + a, b + c, values ? H(a, c) : 0.0);
      }
    }
  }
  const int fi = fisherIndex();
  FisherHess Hf = FisherHess::Zero();
  if (values != nullptr) {
    const FisherVec f = Eigen::Map<const FisherVec>(w + fi).cwiseProduct(p_.fisher_scale);
    p_.information.evaluate(f, nullptr, &Hf);
    Hf = sigma * p_.fisher_scale.asDiagonal() * Hf * p_.fisher_scale.asDiagonal();
  }
  for (int a = 0; a < kNf; ++a)
    for (int c = 0; c <= a; ++c) put(fi + a, fi + c, Hf(a, c));
  for (int k = 1; k <= p_.N; ++k) {
    const int pb = blockIndex(k);
    for (int j = 0; j < nobs_; ++j) {
      const int ni = normalIndex(k, j);
      const int row = obstacleRow(k, j);
      double l1 = 0.0;
      Mat3 Hn = Mat3::Zero();
      if (values != nullptr) {
        const auto& ob = p_.obstacles[static_cast<size_t>(j)];
        l1 = lambda[row];
        const double l2 = lambda[row + 1];
        const Vec3 n = Eigen::Map<const Vec3>(w + ni);
        const Vec3 Qn = ob.shape * n;
        const double s = std::sqrt(n.dot(Qn) + p_.support_epsilon * p_.support_epsilon);
        Hn = -l1 * (ob.shape / s - Qn * Qn.transpose() / (s * s * s)) + 2.0 * l2 * Mat3::Identity();
      }
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) put(ni + a, pb + c, a == c ? l1 : 0.0);
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c <= a; ++c) put(ni + a, ni + c, Hn(a, c));
    }
  }
  return idx;
}

void PlannerNlp::variableBounds(double* lo, double* hi) const {
  std::fill(lo, lo + n_, -kInf);
  std::fill(hi, hi + n_, kInf);
  for (int k = 0; k <= p_.N; ++k) {
    const int b = blockIndex(k);
    if (k == 0) {
      for (int i = 0; i < 13; ++i) lo[b + i] = hi[b + i] = p_.x0(i);
      for (int i = 0; i < kNinfo; ++i) lo[b + kS + i] = hi[b + kS + i] = 0.0;
    } else {
      const size_t kn = static_cast<size_t>(k);
      for (int i = 0; i < 3; ++i) {
        lo[b + i] = p_.position_min_per_node.empty() ? p_.position_min(i) : p_.position_min_per_node[kn](i);
        hi[b + i] = p_.position_max_per_node.empty() ? p_.position_max(i) : p_.position_max_per_node[kn](i);
        lo[b + 3 + i] = -p_.velocity_max(i);
        hi[b + 3 + i] = p_.velocity_max(i);
        lo[b + 10 + i] = -p_.omega_max(i);
        hi[b + 10 + i] = p_.omega_max(i);
      }
    }
    for (int i = 0; i < 3; ++i) {
      const bool last = k == p_.N;
      lo[b + kU + i] = last ? 0.0 : -p_.force_max(i);
      hi[b + kU + i] = last ? 0.0 : p_.force_max(i);
      lo[b + kU + 3 + i] = last ? 0.0 : -p_.torque_max(i);
      hi[b + kU + 3 + i] = last ? 0.0 : p_.torque_max(i);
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
    lo[r] = p_.clearance_per_node.empty() ? p_.clearance : p_.clearance_per_node[static_cast<size_t>(k)];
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
      d[b + 3 + i] = 1.0 / p_.velocity_scale(i);
      d[b + 10 + i] = 1.0 / p_.omega_scale(i);
      d[b + kU + i] = 1.0 / p_.force_max(i);
      d[b + kU + 3 + i] = 1.0 / p_.torque_max(i);
    }
    for (int i = 0; i < kPsiRows; ++i) d[b + kS + i] = kSensitivityScale;
    for (int i = 0; i < 3; ++i) d[b + kW + i] = 1.0 / p_.velocity_scale(i);
  }
}

bool PlannerNlp::get_scaling_parameters(Ipopt::Number& obj_scaling, bool& use_x_scaling, Ipopt::Index n,
                                        Ipopt::Number* x_scaling, bool& use_g_scaling, Ipopt::Index m,
                                        Ipopt::Number* g_scaling) {
  obj_scaling = 1.0;
  use_x_scaling = true;
  variableScaling(x_scaling);
  use_g_scaling = true;
  std::fill(g_scaling, g_scaling + m, 1.0);
  for (int k = 0; k < p_.N; ++k) {
    const int bn = blockIndex(k + 1);
    const int row = kRowsPerStage * k;
    for (int i = 0; i < kRowsPerStage; ++i) g_scaling[row + i] = x_scaling[bn + i];
  }
  // World force rows in units of their limit (like the force variables in units of theirs).
  for (int k = 0; k < p_.N; ++k) {
    if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
      for (int i = 0; i < 3; ++i) g_scaling[forceRow(k) + i] = 1.0 / p_.force_max_world(i);
    } else if (p_.force_constraint == WorldForceConstraint::kBall) {
      const double rad = p_.force_max_world.minCoeff();
      g_scaling[forceRow(k)] = 1.0 / (rad * rad);
    }
  }
  (void)n;
  return true;
}

bool PlannerNlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                              IndexStyleEnum& index_style) {
  n = n_;
  m = m_;
  nnz_jac_g = nnz_jac_;
  nnz_h_lag = nnz_h_;
  index_style = C_STYLE;
  return true;
}

bool PlannerNlp::get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index,
                                 Ipopt::Number* g_l, Ipopt::Number* g_u) {
  variableBounds(x_l, x_u);
  constraintBounds(g_l, g_u);
  return true;
}

bool PlannerNlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                                    Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) {
  if (init_x) std::copy(start.data(), start.data() + n, x);
  if (init_z || init_lambda) {
    if (!start_has_multipliers) return false;
    if (init_z) {
      std::copy(start_zl.data(), start_zl.data() + n, z_L);
      std::copy(start_zu.data(), start_zu.data() + n, z_U);
    }
    if (init_lambda) std::copy(start_lambda.data(), start_lambda.data() + m, lambda);
  }
  return true;
}

bool PlannerNlp::eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj_value) {
  obj_value = objective(x);
  return std::isfinite(obj_value);
}

bool PlannerNlp::eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* grad_f) {
  objectiveGradient(x, grad_f);
  return true;
}

bool PlannerNlp::eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) {
  constraints(x, g);

  for (int i = 0; i < m_; ++i)
    if (!std::isfinite(g[i])) return false;
  return true;
}

bool PlannerNlp::eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index,
                            Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  if (values == nullptr) {
    jacobian(nullptr, iRow, jCol, nullptr);
  } else {
    jacobian(x, nullptr, nullptr, values);
    last_jac_w_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    have_last_jac_w_ = true;
  }
  return true;
}

bool PlannerNlp::eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
                        const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
                        Ipopt::Number* values) {
  if (values == nullptr) {
    hessian(nullptr, 0.0, nullptr, iRow, jCol, nullptr);
  } else {
    hessian(x, obj_factor, lambda, nullptr, nullptr, values);
  }
  return true;
}

bool PlannerNlp::intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number, Ipopt::Number,
                                       Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                       Ipopt::Number, Ipopt::Index, const Ipopt::IpoptData*,
                                       Ipopt::IpoptCalculatedQuantities*) {
  if (have_last_jac_w_ && maxViolation(last_jac_w_.data()) <= feasibility_tolerance) {
    const double obj = objective(last_jac_w_.data());
    if (std::isfinite(obj) && (!outcome.best_feasible || obj < outcome.best_objective)) {
      outcome.best_feasible = true;
      outcome.best_w = last_jac_w_;
      outcome.best_objective = obj;
    }
  }
  if (cancel != nullptr && cancel->load()) return false;
  return std::chrono::steady_clock::now() < deadline;
}

void PlannerNlp::finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                                   const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                                   const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number obj_value,
                                   const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) {
  outcome.status = status;
  outcome.finalized = true;
  outcome.w = Eigen::Map<const Eigen::VectorXd>(x, n);
  outcome.zl = Eigen::Map<const Eigen::VectorXd>(z_L, n);
  outcome.zu = Eigen::Map<const Eigen::VectorXd>(z_U, n);
  outcome.lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  outcome.objective = obj_value;
  outcome.iterations = ip_data ? ip_data->iter_count() : 0;
  outcome.kkt_error = ip_cq ? ip_cq->unscaled_curr_nlp_error() : std::nan("");
  if (maxViolation(x) <= feasibility_tolerance) {
    const double obj = objective(x);
    if (std::isfinite(obj) && (!outcome.best_feasible || obj <= outcome.best_objective)) {
      outcome.best_feasible = true;
      outcome.best_w = outcome.w;
      outcome.best_objective = obj;
    }
  }
}

}  // namespace local_planner
}  // namespace rattle
