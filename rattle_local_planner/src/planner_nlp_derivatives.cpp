// The exact first and second derivatives of PlannerNlp: the constraint Jacobian and the Hessian of
// the Lagrangian (sparse, with their structure), from the stage maps of stage_model.h.
#include <cmath>
#include <cstring>

#include "nlp_layout.h"
#include "rattle/local_planner/dual.h"
#include "rattle/local_planner/planner_nlp.h"

#include <stdexcept>
#include "rattle/local_planner/stage_model.h"
#include "rattle/model/rigid_body.h"

namespace rattle {
namespace local_planner {

using namespace nlp_layout;

namespace {

// Active (nonlinear) variables of the rigid-body step inside a block: q, omega (kPhiState), F, tau.
constexpr int kPhiState = kNx - kQuat;
constexpr int kPhiN = kPhiState + model::kNu;
constexpr int kPhiMap[kPhiN] = {kQuat,      kQuat + 1,  kQuat + 2,  kQuat + 3,  kOmega,     kOmega + 1, kOmega + 2,
                              kForce,     kForce + 1, kForce + 2, kTorque,    kTorque + 1, kTorque + 2};
// (omega, tau): the variables Psi is nonlinear in.
constexpr int kZMap[6] = {kOmega, kOmega + 1, kOmega + 2, kTorque, kTorque + 1, kTorque + 2};

using D13 = Dual<kPhiN, false>;
using D6 = Dual<6, false>;

// The seeded inputs of the rigid-body step of block `block`: x and u, seeded on (q, omega, F, tau)
// (kPhiMap order; the rates do not depend on r and v).
void seedRigid(const double* block, D13* x, D13* u) {
  for (int i = 0; i < kQuat; ++i) x[i] = D13(block[i]);
  for (int i = kQuat; i < kNx; ++i) x[i] = D13::variable(block[i], i - kQuat);
  for (int i = 0; i < model::kNu; ++i) u[i] = D13::variable(block[kU + i], kPhiState + i);
}

// The seeded inputs of the attitude information step Psi of block `block`: z = (omega, S_w, S_phi)
// and tau, seeded on (omega, tau) (kZMap order; Psi is affine in S_w, S_phi).
void seedInformation(const double* block, D6* z, D6* tau) {
  for (int i = 0; i < 3; ++i) {
    z[i] = D6::variable(block[kOmega + i], i);
    tau[i] = D6::variable(block[kTorque + i], 3 + i);
  }
  for (int i = 0; i < kPsiRows; ++i) z[3 + i] = D6(block[kS + i]);
}

// The rates of one column of (S_w, S_phi) (s = [S_w(., c); S_phi(., c)], the sensitivities to I_c)
// at body rate w: s' = M(w) s + (the column's direct term), with the same M for every column
// (stage_model.h, attitudeInformationRates). Writes out = M(w) X, row by row from M's four
// nonzeros per row.
using Mat6 = Eigen::Matrix<double, 6, 6>;
void columnRatesTimes(const double* w, const double* inertia, const double* gain, const Mat6& X, Mat6* out) {
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const int k = (i + 2) % 3;
    const double ci = -(inertia[k] - inertia[j]) * (1.0 / inertia[i]);
    const double kpp = gain[4 * i], kpw = gain[4 * i + 1], kwp = gain[4 * i + 2], kww = gain[4 * i + 3];
    // S_w row i: A(i, j) S_w(j) + A(i, k) S_w(k) - K_ww S_w(i) - K_wp S_phi(i), A(i, j) = w_k ci, A(i, k) = w_j ci.
    out->row(i) = (w[k] * ci) * X.row(j) + (w[j] * ci) * X.row(k) - kww * X.row(i) - kwp * X.row(3 + i);
    // S_phi row i: (1 - K_pw) S_w(i) - w_j S_phi(k) + w_k S_phi(j) - K_pp S_phi(i).
    out->row(3 + i) = (1.0 - kpw) * X.row(i) - w[j] * X.row(3 + k) + w[k] * X.row(3 + j) - kpp * X.row(3 + i);
  }
}

// Phi = d s+ / d s of the RK4 step of the column system at the stage points' body rates ws[s]:
// dk_1 = M_1, dk_s = M_s (I + c_s h dk_{s-1}) (c = 1/2, 1/2, 1), Phi = I + (h/6)(dk_1 + 2 dk_2 + 2 dk_3 + dk_4).
Mat6 columnTransition(const double (&ws)[4][3], const double* inertia, const double* gain, double h) {
  const double step[3] = {0.5 * h, 0.5 * h, h};
  const Mat6 I = Mat6::Identity();
  Mat6 dk[4];
  columnRatesTimes(ws[0], inertia, gain, I, &dk[0]);
  for (int s = 1; s < 4; ++s) {
    const Mat6 X = I + step[s - 1] * dk[s - 1];
    columnRatesTimes(ws[s], inertia, gain, X, &dk[s]);
  }
  return I + (h / 6.0) * (dk[0] + 2.0 * (dk[1] + dk[2]) + dk[3]);
}

// The Jacobian of the rigid-body step with respect to x and u, from the forward duals: writes the
// stage points y (kept for the Hessian). The rates do not depend on r and v, and r' = v: the r and
// v columns of A are the identity plus dt in the (r, v) block.
void rigidStepJacobian(const double* block, double inv_mass, const double* inertia, double dt, D13 (&y)[4][kNx],
                       model::StateJac* A, model::InputJac* B) {
  D13 x[kNx], u[model::kNu], k[3][kNx], out[kNx];
  seedRigid(block, x, u);
  rk4RigidStagePoints(x, u, inv_mass, inertia, dt, y, k);
  rk4RigidFromStagePoints(x, u, inv_mass, inertia, dt, y, k, out);
  for (int i = 0; i < kNx; ++i) {
    for (int j = 0; j < kQuat; ++j) (*A)(i, j) = i == j ? 1.0 : 0.0;
    for (int j = 0; j < kPhiState; ++j) (*A)(i, kQuat + j) = out[i].g(j);
    for (int j = 0; j < model::kNu; ++j) (*B)(i, j) = out[i].g(kPhiState + j);
  }
  for (int i = 0; i < 3; ++i) (*A)(kPos + i, kVel + i) = dt;
}

// The Jacobian of Psi's S_w and S_phi outputs (kPsiRows rows) with respect to its kPsiN variables
// (psiVar order), from 6 forward directions instead of kPsiN = 24; writes the stage points y
// (kept for the Hessian). Psi is linear in (S_w, S_phi) column by column of S (column c: the
// sensitivities to I_c, entries 3 r + c), and every column evolves under the same linear map,
// whose coefficients depend on omega alone (columnRates): so an output of column c depends on
// column c only, through a 6 x 6 map Phi that is the same for every column, the RK4 step's
// sensitivity of that linear system at the stage points' omega (model::rk4Sensitivity). The
// duals, seeded on omega and tau, give the other columns.
void sensitivityJacobian(const double* block, const double* inertia, const double* gain, double dt,
                         D6 (&y)[4][kNz], double jac[kPsiRows][kPsiN]) {
  D6 z[kNz], tau[3], k[3][kNz], out[kNz];
  seedInformation(block, z, tau);
  rk4AttitudeInformationStagePoints(z, tau, inertia, gain, dt, y, k);
  rk4AttitudeInformationFromStagePoints(z, tau, inertia, gain, dt, y, k, out);
  double ws[4][3];
  for (int s = 0; s < 4; ++s)
    for (int i = 0; i < 3; ++i) ws[s][i] = y[s][i].v;
  const Mat6 Phi = columnTransition(ws, inertia, gain, dt);
  for (int i = 0; i < kPsiRows; ++i) {
    const int zi = 3 + i;  // S_w entries 3..11, S_phi entries 12..20
    const int half = zi < 12 ? 0 : 1;
    const int r = (zi - 3 - 9 * half) / 3, c = (zi - 3 - 9 * half) % 3;
    double* row = jac[i];
    const auto& g = out[zi].g;
    for (int j = 0; j < 3; ++j) row[j] = g(j);            // omega
    for (int j = 0; j < 3; ++j) row[kNz + j] = g(3 + j);  // tau
    for (int rp = 0; rp < 3; ++rp) {
      for (int cp = 0; cp < 3; ++cp) {
        row[3 + 3 * rp + cp] = cp == c ? Phi(3 * half + r, rp) : 0.0;
        row[12 + 3 * rp + cp] = cp == c ? Phi(3 * half + r, 3 + rp) : 0.0;
      }
    }
  }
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
      for (int i = 0; i < kPsiRows; ++i) mark(kS + i, a);
    }
    for (int r = 0; r < 3; ++r)
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) {
          mark(kS + 3 * r + a, kS + 3 * r + c);
          mark(kP + 3 * r + a, kP + 3 * r + c);
        }
    // The lower-triangle entries the Hessian writes per block, row by row (see hessian()).
    for (int a = 0; a < B; ++a) {
      for (int c = 0; c <= a; ++c) {
        if (nz[a][c] || (a >= kQuat && c >= kQuat)) {
          row[kept] = a;
          col[kept] = c;
          ++kept;
        }
      }
    }
  }
  int kept{0};
  int row[PlannerNlp::kBlock * PlannerNlp::kBlock];
  int col[PlannerNlp::kBlock * PlannerNlp::kBlock];
};
const BlockPattern& blockPattern() {
  static const BlockPattern p;
  return p;
}

// World force of stage block `block` and its gradient: variables q then F.
void worldForceStep(const double* block, Dual<7, false>* out) {
  using D = Dual<7, false>;
  D q[4], f[3];
  for (int i = 0; i < 4; ++i) q[i] = D::variable(block[kQuat + i], i);
  for (int i = 0; i < 3; ++i) f[i] = D::variable(block[kForce + i], 4 + i);
  worldForce(q, f, out);
}
constexpr int kWorldForceMap[7] = {kQuat, kQuat + 1, kQuat + 2, kQuat + 3, kForce, kForce + 1, kForce + 2};

/// Where the entries of a sparse matrix go, entry by entry, counting them: its values (ValueSink)
/// or its structure (StructureSink; nothing but the count when rows is null). The bodies of
/// jacobian() and hessian() are written once for both, so writing a value does not branch.
struct ValueSink {
  static constexpr bool kValues = true;
  double* values;
  int count{0};
  void put(int, int, double v) { values[count++] = v; }
};
struct StructureSink {
  static constexpr bool kValues = false;
  int* rows;
  int* cols;
  int count{0};
  void put(int r, int c, double) {
    if (rows != nullptr) {
      rows[count] = r;
      cols[count] = c;
    }
    ++count;
  }
};

}  // namespace

const StageForward& PlannerNlp::stageForward(int k, const double* w) const {
  StageForward& fw = forward_[static_cast<size_t>(k)];
  const double* block = w + blockIndex(k);
  if (fw.valid && std::memcmp(fw.block, block, sizeof fw.block) == 0) return fw;
  std::memcpy(fw.block, block, sizeof fw.block);
  fw.valid = true;
  D13 x[kNx], u[model::kNu], kr[3][kNx];
  seedRigid(block, x, u);
  rk4RigidStagePoints(x, u, inv_mass_, inertia_, p_.dt, fw.rigid, kr);
  D6 z[kNz], tau[3], ki[3][kNz];
  seedInformation(block, z, tau);
  rk4AttitudeInformationStagePoints(z, tau, inertia_, p_.fisher_model.gain[static_cast<size_t>(k)].data(), p_.dt,
                                    fw.info, ki);
  return fw;
}

int PlannerNlp::stageJacobianEntries() const {
  StructureSink one{nullptr, nullptr}, all{nullptr, nullptr};
  jacobianStages(nullptr, 0, 1, one);
  jacobianStages(nullptr, 0, p_.N, all);
  if (all.count != p_.N * one.count) throw std::logic_error("PlannerNlp: stages with different Jacobian entry counts");
  return one.count;
}

int PlannerNlp::blockHessianEntries() const {
  StructureSink one{nullptr, nullptr}, all{nullptr, nullptr};
  hessianBlocks(nullptr, 0.0, nullptr, 0, 1, one);
  hessianBlocks(nullptr, 0.0, nullptr, 0, p_.N + 1, all);
  if (all.count != (p_.N + 1) * one.count) throw std::logic_error("PlannerNlp: blocks with different Hessian entry counts");
  return one.count;
}

int PlannerNlp::jacobian(const double* w, int* rows, int* cols, double* values, ForkJoin* fj) const {
  if (values != nullptr) {
    // The stage rows come first, the same number of entries per stage: the helper thread (if any)
    // writes the second half of the stages' entries in place while this one writes the rest.
    const int half = p_.N / 2;
    ValueSink tail{values + static_cast<std::ptrdiff_t>(half) * jac_per_stage_};
    auto second = [&]() { jacobianStages(w, half, p_.N, tail); };
    ValueSink sink{values};
    auto first = [&]() { jacobianStages(w, 0, half, sink); };
    if (fj != nullptr && fj->threaded()) {
      fj->both(second, first);
    } else {
      first();
      second();
    }
    sink.count += tail.count;
    jacobianOther(w, sink);
    return sink.count;
  }
  StructureSink sink{rows, cols};
  jacobianStages(nullptr, 0, p_.N, sink);
  jacobianOther(nullptr, sink);
  return sink.count;
}

template <class Sink>
void PlannerNlp::jacobianStages(const double* w, int k0, int k1, Sink& sink) const {
  constexpr bool values = Sink::kValues;
  auto put = [&sink](int r, int c, double v) { sink.put(r, c, v); };
  model::StateJac A = model::StateJac::Zero();
  model::InputJac B = model::InputJac::Zero();
  double psi_jac[kPsiRows][kPsiN] = {};
  for (int k = k0; k < k1; ++k) {
    const int b = blockIndex(k);
    const int bn = blockIndex(k + 1);
    const int row = kRowsPerStage * k;
    if constexpr (values) {
      StageForward& fw = forward_[static_cast<size_t>(k)];
      std::memcpy(fw.block, w + b, sizeof fw.block);
      fw.valid = true;
      rigidStepJacobian(w + b, inv_mass_, inertia_, p_.dt, fw.rigid, &A, &B);
      sensitivityJacobian(w + b, inertia_, p_.fisher_model.gain[static_cast<size_t>(k)].data(), p_.dt, fw.info,
                          psi_jac);
    }
    for (int i = 0; i < kNx; ++i) {
      put(row + i, bn + i, 1.0);
      for (int j = 0; j < kNx; ++j) put(row + i, b + j, -A(i, j));
      for (int j = 0; j < 6; ++j) put(row + i, b + kU + j, -B(i, j));
    }
    for (int i = 0; i < kPsiRows; ++i) {
      const int r = row + kRowAttitudeInfo + i;
      put(r, bn + kS + i, 1.0);
      for (int j = 0; j < kPsiN; ++j) put(r, b + psiVar(j), -psi_jac[i][j]);
    }
    const double a = p_.fisher_model.vel_decay[static_cast<size_t>(k)];
    const double bk = p_.fisher_model.vel_gain[static_cast<size_t>(k)];
    for (int i = 0; i < 3; ++i) {
      const int r = row + kRowVelocityInfo + i;
      put(r, bn + kW + i, 1.0);
      put(r, b + kW + i, -a);
      put(r, bn + kVel + i, -bk);
      put(r, b + kVel + i, bk);
    }
  }
}

template <class Sink>
void PlannerNlp::jacobianOther(const double* w, Sink& sink) const {
  constexpr bool values = Sink::kValues;
  auto put = [&sink](int r, int c, double v) { sink.put(r, c, v); };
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
      if constexpr (values) {
        const auto& ob = p_.obstacles[static_cast<size_t>(j)];
        n = Eigen::Map<const Vec3>(w + ni);
        d = Eigen::Map<const Vec3>(w + pb) - ob.center_world;
        Qn = ob.shape * n;
        s = std::sqrt(n.dot(Qn) + p_.support_epsilon * p_.support_epsilon);
      }
      // Terminal braking: - psi(u^T v) / (2 a_b) (u the obstacle's braking normal) adds -psi' u on v.
      const bool brake = brakingNode(k);
      Vec3 dv = Vec3::Zero();
      if constexpr (values) {
        if (brake) {
          const BrakeTerm b = brakingDepth(j, Eigen::Map<const Vec3>(w + pb + model::kVel));
          dv = -b.d1 * p_.terminal_brake_normal[static_cast<size_t>(j)];
        }
      }
      for (int i = 0; i < 3; ++i) put(row, pb + kPos + i, n(i));
      if (brake) {
        for (int i = 0; i < 3; ++i) put(row, pb + model::kVel + i, dv(i));
      }
      for (int i = 0; i < 3; ++i) put(row, ni + i, d(i) - Qn(i) / s);
      for (int i = 0; i < 3; ++i) put(row + 1, ni + i, 2.0 * n(i));
    }
  }
  if (numBoundBrakeRows() > 0) {
    const int bN = blockIndex(p_.N);
    for (int q = 0; q < kBoundBrakeRows; ++q) {
      const int i = q / 2;
      put(boundBrakeRow() + q, bN + kPos + i, 1.0);
      put(boundBrakeRow() + q, bN + model::kVel + i, values ? boundBrakeTerm(q, w[bN + model::kVel + i]).d1 : 0.0);
    }
  }
  if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
    Dual<7, false> fw[3];
    for (int k = 0; k < p_.N; ++k) {
      const int b = blockIndex(k);
      if constexpr (values) worldForceStep(w + b, fw);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 7; ++j) put(forceRow(k) + i, b + kWorldForceMap[j], values ? fw[i].g(j) : 0.0);
    }
  } else if (p_.force_constraint == WorldForceConstraint::kBall) {
    for (int k = 0; k < p_.N; ++k) {
      const int b = blockIndex(k);
      for (int j = 0; j < 3; ++j) put(forceRow(k), b + kU + j, values ? 2.0 * w[b + kU + j] : 0.0);
    }
  }
}

int PlannerNlp::hessian(const double* w, double sigma, const double* lambda, int* rows, int* cols,
                        double* values, ForkJoin* fj) const {
  if (values != nullptr) {
    // The blocks come first, the same number of entries per block: split like jacobian()'s stages
    // (each stage's forward passes are then read and written by one thread only).
    const int half = (p_.N + 1) / 2;
    ValueSink tail{values + static_cast<std::ptrdiff_t>(half) * hess_per_block_};
    auto second = [&]() { hessianBlocks(w, sigma, lambda, half, p_.N + 1, tail); };
    ValueSink sink{values};
    auto first = [&]() { hessianBlocks(w, sigma, lambda, 0, half, sink); };
    if (fj != nullptr && fj->threaded()) {
      fj->both(second, first);
    } else {
      first();
      second();
    }
    sink.count += tail.count;
    hessianOther(w, sigma, lambda, sink);
    return sink.count;
  }
  StructureSink sink{rows, cols};
  hessianBlocks(nullptr, sigma, nullptr, 0, p_.N + 1, sink);
  hessianOther(nullptr, sigma, nullptr, sink);
  return sink.count;
}

template <class Sink>
void PlannerNlp::hessianBlocks(const double* w, double sigma, const double* lambda, int k0, int k1, Sink& sink) const {
  constexpr bool values = Sink::kValues;
  auto put = [&sink](int r, int c, double v) { sink.put(r, c, v); };
  constexpr int kStage = kBlock;  // x, S, u
  Eigen::Matrix<double, kStage, kStage> H;
  for (int k = k0; k < k1; ++k) {
    const int b = blockIndex(k);
    if constexpr (values) {
      H.setZero();
      const auto& Q = k == p_.N ? p_.q_terminal : p_.q_stage;
      for (int i = 0; i < kNx; ++i) H(i, i) += sigma * 2.0 * Q(i);
      if (k < p_.N) {
        for (int i = 0; i < 6; ++i) H(kU + i, kU + i) += sigma * 2.0 * p_.r_input(i);
        const int row = kRowsPerStage * k;
        const StageForward& fw = stageForward(k, w);
        // Rigid-body step: Hessian of -lambda^T Phi as the forward derivative of its reverse-mode gradient.
        // Seeded on (q, omega, u) (kPhiMap): the rates do not depend on r and v.
        D13 xd[kNx], ud[model::kNu], xb[kNx], ub[model::kNu];
        double mlam[kNx];
        seedRigid(w + b, xd, ud);
        for (int i = 0; i < kNx; ++i) mlam[i] = -lambda[row + i];
        rk4RigidVjpAt(fw.rigid, ud, inv_mass_, inertia_, p_.dt, mlam, xb, ub);
        for (int a = 0; a < kPhiN; ++a) {
          const auto& g = a < kPhiState ? xb[kQuat + a].g : ub[a - kPhiState].g;
          for (int c = 0; c < kPhiN; ++c) H(kPhiMap[a], kPhiMap[c]) += g(c);
        }
        // Attitude information step Psi(z, S), z = (omega, tau), affine in S = (S_w, S_phi): the
        // Hessian of -lambda_S^T Psi as the forward derivative (seeded on z) of its reverse-mode
        // gradient. The gradient's z part gives the (z, z) block, its S part the mixed (S, z)
        // block; the (S, S) block is zero. (The velocity information rows are linear.)
        D6 zz[kNz], tz[3], zb[kNz], tb[3];
        seedInformation(w + b, zz, tz);
        double ml[kNz] = {0.0, 0.0, 0.0};
        for (int i = 0; i < kPsiRows; ++i) ml[3 + i] = -lambda[row + kRowAttitudeInfo + i];
        rk4AttitudeInformationVjpAt(fw.info, tz, inertia_, p_.fisher_model.gain[static_cast<size_t>(k)].data(), p_.dt,
                                    ml, zb, tb);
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
        for (int i = 0; i < 3; ++i) H(kForce + i, kForce + i) += cm;
        // Executable world force rows (inside the block's (q, F) entries, already in the structure).
        if (p_.force_constraint == WorldForceConstraint::kWorldBox) {
          const Eigen::Matrix<double, 7, 7> Hf = worldForceHessian(w + b + kQuat, w + b + kForce, lambda + forceRow(k));
          for (int a = 0; a < 7; ++a)
            for (int c = 0; c < 7; ++c) H(kWorldForceMap[a], kWorldForceMap[c]) += Hf(a, c);
        } else if (p_.force_constraint == WorldForceConstraint::kBall) {
          for (int i = 0; i < 3; ++i) H(kForce + i, kForce + i) += 2.0 * lambda[forceRow(k)];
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
    for (int e = 0; e < pat.kept; ++e) put(b + pat.row[e], b + pat.col[e], values ? H(pat.row[e], pat.col[e]) : 0.0);
  }
}

template <class Sink>
void PlannerNlp::hessianOther(const double* w, double sigma, const double* lambda, Sink& sink) const {
  constexpr bool values = Sink::kValues;
  auto put = [&sink](int r, int c, double v) { sink.put(r, c, v); };
  const int fi = fisherIndex();
  FisherHess Hf = FisherHess::Zero();
  if constexpr (values) {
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
      if constexpr (values) {
        const auto& ob = p_.obstacles[static_cast<size_t>(j)];
        l1 = lambda[row];
        const double l2 = lambda[row + 1];
        const Vec3 n = Eigen::Map<const Vec3>(w + ni);
        const Vec3 Qn = ob.shape * n;
        const double s = std::sqrt(n.dot(Qn) + p_.support_epsilon * p_.support_epsilon);
        Hn = -l1 * (ob.shape / s - Qn * Qn.transpose() / (s * s * s)) + 2.0 * l2 * Mat3::Identity();
      }
      // Terminal braking, -psi(u^T v) / (2 a_b): on (v, v) -l1 psi'' u u^T / (2 a_b).
      const bool brake = brakingNode(k);
      Mat3 Hvv = Mat3::Zero();
      if constexpr (values) {
        if (brake) {
          const Vec3& u = p_.terminal_brake_normal[static_cast<size_t>(j)];
          Hvv = -l1 * brakingDepth(j, Eigen::Map<const Vec3>(w + pb + model::kVel)).d2 * u * u.transpose();
        }
      }
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) put(ni + a, pb + c, a == c ? l1 : 0.0);
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c <= a; ++c) put(ni + a, ni + c, Hn(a, c));
      if (brake) {
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c <= a; ++c) put(pb + model::kVel + a, pb + model::kVel + c, Hvv(a, c));
      }
    }
  }
  // The world bounds' braking rows: on (v_i, v_i) lambda_q times the term's second derivative.
  if (numBoundBrakeRows() > 0) {
    const int bN = blockIndex(p_.N);
    for (int q = 0; q < kBoundBrakeRows; ++q) {
      const int vi = bN + model::kVel + q / 2;
      put(vi, vi, values ? lambda[boundBrakeRow() + q] * boundBrakeTerm(q, w[vi]).d2 : 0.0);
    }
  }
}


}  // namespace local_planner
}  // namespace rattle
