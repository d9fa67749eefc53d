#include "rattle/local_planner/stage_kkt.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace rattle {
namespace local_planner {

namespace {
constexpr int kBorderStage = -2;
constexpr int kFixed = -1;
constexpr int kIneq = -3;
// Dst::mat: the matrix an entry goes to.
constexpr int kMatH = 0;
constexpr int kMatA = 1;       // -Jc on z_k
constexpr int kMatElower = 2;  // E_k's strictly lower entries (Ev)
constexpr int kMatG = 3;       // Fisher rows
constexpr int kMatB = 4;       // -Jc on vd_k
constexpr int kMatEdiag = 5;   // E_k's diagonal
int flatIndex(const Eigen::MatrixXd& M, int r, int c) { return r + c * static_cast<int>(M.rows()); }
}  // namespace

StageKkt::StageKkt(const PlannerNlp& nlp, const std::vector<char>& fixed, const std::vector<char>& equality,
                   const std::vector<int>& jrows, const std::vector<int>& jcols, const std::vector<int>& hrows,
                   const std::vector<int>& hcols) {
  n_ = nlp.numVariables();
  m_ = nlp.numConstraints();
  N_ = nlp.problem().N;
  rows_per_stage_ = PlannerNlp::kRowsPerStage;
  fisher_row_ = nlp.fisherRow();
  fisher_var_ = nlp.fisherIndex();
  constexpr int kZ = PlannerNlp::kU;  // x, S_w, S_phi, w
  auto fail = [](const std::string& what) { throw std::invalid_argument("StageKkt: " + what); };

  var_stage_.assign(static_cast<size_t>(n_), kFixed);
  var_local_.assign(static_cast<size_t>(n_), -1);
  // The controls that enter a stage or Fisher row; the others are stage-local (eliminated first).
  std::vector<char> in_rows(static_cast<size_t>(n_), 0);
  for (size_t i = 0; i < jrows.size(); ++i) {
    if (jrows[i] < fisher_row_ + kNf) in_rows[static_cast<size_t>(jcols[i])] = 1;
  }
  st_.resize(static_cast<size_t>(N_ + 1));
  for (int k = 0; k <= N_; ++k) {
    Stage& s = st_[static_cast<size_t>(k)];
    const int b = nlp.blockIndex(k);
    int nfixed = 0;
    for (int i = 0; i < kZ; ++i) nfixed += fixed[static_cast<size_t>(b + i)] ? 1 : 0;
    if (nfixed != 0 && !(k == 0 && nfixed == kZ)) {
      fail("stage " + std::to_string(k) + " has fixed state variables (only the whole x_0 may be fixed)");
    }
    if (nfixed == 0) {
      for (int i = 0; i < kZ; ++i) s.var.push_back(b + i);
    }
    s.nz = static_cast<int>(s.var.size());
    std::vector<int> controls;
    for (int i = kZ; i < PlannerNlp::kBlock; ++i) {
      if (!fixed[static_cast<size_t>(b + i)]) controls.push_back(b + i);
    }
    if (k >= 1) {
      for (int j = 0; j < nlp.numObstacles(); ++j) {
        for (int i = 0; i < 3; ++i) {
          const int v = nlp.normalIndex(k, j) + i;
          if (!fixed[static_cast<size_t>(v)]) controls.push_back(v);
        }
      }
    }
    for (int v : controls) {
      if (in_rows[static_cast<size_t>(v)]) s.var.push_back(v);
    }
    s.nd = static_cast<int>(s.var.size()) - s.nz;
    for (int v : controls) {
      if (!in_rows[static_cast<size_t>(v)]) s.var.push_back(v);
    }
    s.nv = static_cast<int>(s.var.size()) - s.nz;
    s.nl = s.nv - s.nd;
    for (size_t l = 0; l < s.var.size(); ++l) {
      var_stage_[static_cast<size_t>(s.var[l])] = k;
      var_local_[static_cast<size_t>(s.var[l])] = static_cast<int>(l);
    }
    const int nk = s.nz + s.nv;
    s.H = Eigen::MatrixXd::Zero(nk, nk);
    s.G = Eigen::MatrixXd::Zero(kNf, nk);
    if (k < N_) {
      s.A = Eigen::MatrixXd::Zero(rows_per_stage_, s.nz);
      s.B = Eigen::MatrixXd::Zero(rows_per_stage_, s.nd);
      s.Ediag = Eigen::VectorXd::Zero(rows_per_stage_);
    }
  }
  for (int q = 0; q < kNf; ++q) {
    const int v = fisher_var_ + q;
    if (fixed[static_cast<size_t>(v)]) fail("a Fisher entry is fixed");
    var_stage_[static_cast<size_t>(v)] = kBorderStage;
    var_local_[static_cast<size_t>(v)] = q;
  }
  for (int i = 0; i < n_; ++i) {
    if (var_stage_[static_cast<size_t>(i)] == kFixed && !fixed[static_cast<size_t>(i)]) {
      fail("variable " + std::to_string(i) + " belongs to no stage");
    }
    if (fixed[static_cast<size_t>(i)]) fixed_index_.push_back(i);
  }
  Hff_ = Eigen::MatrixXd::Zero(kNf, kNf);
  Gf_ = Eigen::MatrixXd::Zero(kNf, kNf);

  // Jacobian entries.
  std::vector<int> ineq_of_row(static_cast<size_t>(m_), -1);
  jdst_.resize(jrows.size());
  for (size_t i = 0; i < jrows.size(); ++i) {
    const int r = jrows[i], c = jcols[i];
    const int cs = var_stage_[static_cast<size_t>(c)];
    const int cl = var_local_[static_cast<size_t>(c)];
    Dst& d = jdst_[i];
    if (cs == kFixed) continue;
    if (r < fisher_row_) {
      const int k = r / rows_per_stage_;
      const int rl = r - k * rows_per_stage_;
      if (!equality[static_cast<size_t>(r)]) fail("a stage row is not an equality");
      Stage& s = st_[static_cast<size_t>(k)];
      if (cs == k && cl < s.nz) {
        d = Dst{k, kMatA, flatIndex(s.A, rl, cl), -1};
      } else if (cs == k && cl < s.nz + s.nd) {
        d = Dst{k, kMatB, flatIndex(s.B, rl, cl - s.nz), -1};
      } else if (cs == k + 1 && cl < st_[static_cast<size_t>(k + 1)].nz) {
        if (cl > rl) fail("stage row " + std::to_string(r) + ": E_k is not lower triangular");
        d = cl == rl ? Dst{k, kMatEdiag, rl, -1} : Dst{k, kMatElower, rl, cl};  // (row, column): Ev's index below
      } else {
        fail("stage row " + std::to_string(r) + " reaches beyond stages k, k + 1");
      }
    } else if (r < fisher_row_ + kNf) {
      const int q = r - fisher_row_;
      if (cs == kBorderStage) {
        d = Dst{kBorderStage, kMatG, flatIndex(Gf_, q, cl), -1};
      } else {
        d = Dst{cs, kMatG, flatIndex(st_[static_cast<size_t>(cs)].G, q, cl), -1};
      }
    } else {
      if (equality[static_cast<size_t>(r)]) fail("equality row " + std::to_string(r) + " outside the stage and Fisher rows");
      if (cs == kBorderStage) fail("inequality row " + std::to_string(r) + " on the Fisher entries");
      int& idx = ineq_of_row[static_cast<size_t>(r)];
      if (idx < 0) {
        idx = static_cast<int>(ineq_.size());
        ineq_.push_back(IneqRow{r, cs, {}, {}});
      }
      IneqRow& row = ineq_[static_cast<size_t>(idx)];
      if (row.stage != cs) fail("inequality row " + std::to_string(r) + " spans two stages");
      row.local.push_back(cl);
      row.nz.push_back(static_cast<int>(i));
      d = Dst{kIneq, 0, 0, -1};
    }
  }
  // E_k's structure, fixed by the Jacobian's: lower triangular (the identity but for the velocity
  // information rows' -b_k on v_{k+1}), solved by substitution over its strictly lower entries in
  // row order.
  {
    std::vector<std::vector<std::pair<int, int>>> lower(st_.size());
    for (const Dst& d : jdst_) {
      if (d.mat == kMatElower) lower[static_cast<size_t>(d.where)].emplace_back(d.flat, d.mirror);
    }
    for (size_t k = 0; k < st_.size(); ++k) {
      auto& l = lower[k];
      std::sort(l.begin(), l.end());
      l.erase(std::unique(l.begin(), l.end()), l.end());
      Stage& s = st_[k];
      for (const auto& rc : l) {
        s.Er.push_back(rc.first);
        s.Ec.push_back(rc.second);
      }
      s.Ev.assign(s.Er.size(), 0.0);
    }
    for (Dst& d : jdst_) {
      if (d.mat != kMatElower) continue;
      const auto& l = lower[static_cast<size_t>(d.where)];
      d.flat = static_cast<int>(std::lower_bound(l.begin(), l.end(), std::make_pair(d.flat, d.mirror)) - l.begin());
      d.mirror = -1;
    }
  }
  // Hessian entries.
  hdst_.resize(hrows.size());
  for (size_t i = 0; i < hrows.size(); ++i) {
    const int r = hrows[i], c = hcols[i];
    const int rs = var_stage_[static_cast<size_t>(r)], cs = var_stage_[static_cast<size_t>(c)];
    if (rs == kFixed || cs == kFixed) continue;
    if (rs != cs) fail("Hessian entry (" + std::to_string(r) + ", " + std::to_string(c) + ") couples two stages");
    const int rl = var_local_[static_cast<size_t>(r)], cl = var_local_[static_cast<size_t>(c)];
    const Eigen::MatrixXd& M = rs == kBorderStage ? Hff_ : st_[static_cast<size_t>(rs)].H;
    hdst_[i] = Dst{rs, kMatH, flatIndex(M, rl, cl), rl == cl ? -1 : flatIndex(M, cl, rl)};
  }
  // The stage-local variables' couplings (Hessian entries and inequality rows inside the stage).
  {
    std::vector<std::vector<char>> coupled(st_.size());
    for (size_t k = 0; k < st_.size(); ++k) coupled[k].assign(static_cast<size_t>(st_[k].nz + st_[k].nd), 0);
    auto mark = [&](int k, int a, int b) {  // local indices a, b of stage k
      const Stage& s = st_[static_cast<size_t>(k)];
      const int nc = s.nz + s.nd;
      if (a >= nc && b < nc) coupled[static_cast<size_t>(k)][static_cast<size_t>(b)] = 1;
      if (b >= nc && a < nc) coupled[static_cast<size_t>(k)][static_cast<size_t>(a)] = 1;
    };
    for (size_t i = 0; i < hrows.size(); ++i) {
      const int rs = var_stage_[static_cast<size_t>(hrows[i])];
      if (rs < 0 || rs != var_stage_[static_cast<size_t>(hcols[i])]) continue;
      mark(rs, var_local_[static_cast<size_t>(hrows[i])], var_local_[static_cast<size_t>(hcols[i])]);
    }
    for (const IneqRow& row : ineq_) {
      for (int a : row.local) {
        for (int b : row.local) mark(row.stage, a, b);
      }
    }
    for (size_t k = 0; k < st_.size(); ++k) {
      Stage& s = st_[k];
      if (s.nl == 0) continue;
      for (int a = 0; a < s.nz + s.nd; ++a) {
        if (coupled[k][static_cast<size_t>(a)]) s.lc.push_back(a);
      }
      s.Cl = Eigen::MatrixXd::Zero(s.nl, static_cast<int>(s.lc.size()));
    }
  }
  // A_k = -E_k^-1 Jc_k's structure (z_{k+1} in the same order as z_k): the largest top-right block
  // that is zero in it, A_k = [A_aa 0; A_ba A_bb], if there is one.
  for (int k = 1; k < N_; ++k) {
    Stage& s = st_[static_cast<size_t>(k)];
    if (s.nz != static_cast<int>(s.A.rows())) continue;
    const int nz = s.nz;
    std::vector<std::vector<char>> pat(static_cast<size_t>(nz), std::vector<char>(static_cast<size_t>(nz), 0));
    for (const Dst& d : jdst_) {
      if (d.mat != kMatA || d.where != k) continue;
      const int r = d.flat % static_cast<int>(s.A.rows()), c = d.flat / static_cast<int>(s.A.rows());
      pat[static_cast<size_t>(r)][static_cast<size_t>(c)] = 1;
    }
    for (size_t e = 0; e < s.Er.size(); ++e) {  // forward substitution, rows in increasing order
      auto& row = pat[static_cast<size_t>(s.Er[e])];
      const auto& src = pat[static_cast<size_t>(s.Ec[e])];
      for (int c = 0; c < nz; ++c) row[static_cast<size_t>(c)] |= src[static_cast<size_t>(c)];
    }
    long best = 0;
    for (int p = 1; p < nz; ++p) {
      bool zero = true;
      for (int r = 0; r < p && zero; ++r) {
        for (int c = p; c < nz && zero; ++c) zero = pat[static_cast<size_t>(r)][static_cast<size_t>(c)] == 0;
      }
      if (zero && static_cast<long>(p) * (nz - p) > best) {
        best = static_cast<long>(p) * (nz - p);
        s.split = p;
      }
    }
  }
  rx1_.resize(st_.size());
  ry1_.resize(st_.size());
}

void StageKkt::assemble(const double* hvalues, const double* jvalues, const Eigen::VectorXd& diag_x,
                        const Eigen::VectorXd& diag_s) {
  for (Stage& s : st_) {
    s.H.setZero();
    s.G.setZero();
    s.A.setZero();
    s.B.setZero();
    s.Ediag.setZero();
    std::fill(s.Ev.begin(), s.Ev.end(), 0.0);
    s.e_applied = false;
  }
  Hff_.setZero();
  Gf_.setZero();
  if (hvalues != nullptr) {
    for (size_t i = 0; i < hdst_.size(); ++i) {
      const Dst& d = hdst_[i];
      if (d.where == kFixed) continue;
      double* data = (d.where == kBorderStage ? Hff_ : st_[static_cast<size_t>(d.where)].H).data();
      data[d.flat] += hvalues[i];
      if (d.mirror >= 0) data[d.mirror] += hvalues[i];
    }
  }
  for (size_t i = 0; i < jdst_.size(); ++i) {
    const Dst& d = jdst_[i];
    if (d.where == kFixed || d.where == kIneq) continue;
    if (d.where == kBorderStage) {
      Gf_.data()[d.flat] += jvalues[i];
      continue;
    }
    Stage& s = st_[static_cast<size_t>(d.where)];
    switch (d.mat) {
      case kMatA: s.A.data()[d.flat] -= jvalues[i]; break;  // A_k = -E_k^-1 Jc_z once E_k^-1 is applied
      case kMatB: s.B.data()[d.flat] -= jvalues[i]; break;
      case kMatElower: s.Ev[static_cast<size_t>(d.flat)] += jvalues[i]; break;
      case kMatEdiag: s.Ediag(d.flat) += jvalues[i]; break;
      default: s.G.data()[d.flat] += jvalues[i]; break;
    }
  }
  for (Stage& s : st_) {
    for (size_t l = 0; l < s.var.size(); ++l) s.H(static_cast<int>(l), static_cast<int>(l)) += diag_x(s.var[l]);
  }
  for (int q = 0; q < kNf; ++q) Hff_(q, q) += diag_x(fisher_var_ + q);
  for (const IneqRow& row : ineq_) {
    const double w = diag_s(row.row);
    Eigen::MatrixXd& H = st_[static_cast<size_t>(row.stage)].H;
    for (size_t a = 0; a < row.local.size(); ++a) {
      const double ja = w * jvalues[row.nz[a]];
      for (size_t b = 0; b < row.local.size(); ++b) H(row.local[a], row.local[b]) += ja * jvalues[row.nz[b]];
    }
  }
}

bool StageKkt::definiteOn(const std::vector<char>& mask) const {
  for (const Stage& s : st_) {
    std::vector<int> sel;
    for (size_t l = 0; l < s.var.size(); ++l) {
      if (mask[static_cast<size_t>(s.var[l])]) sel.push_back(static_cast<int>(l));
    }
    if (sel.empty()) continue;
    const int ns = static_cast<int>(sel.size());
    Eigen::MatrixXd B(ns, ns);
    for (int a = 0; a < ns; ++a)
      for (int b = 0; b < ns; ++b) B(a, b) = s.H(sel[static_cast<size_t>(a)], sel[static_cast<size_t>(b)]);
    Eigen::LLT<Eigen::MatrixXd> llt(B);
    if (llt.info() != Eigen::Success) return false;
  }
  return true;
}

bool StageKkt::factor() {
  for (int k = N_; k >= 0; --k) {
    Stage& s = st_[static_cast<size_t>(k)];
    const int nz = s.nz, nd = s.nd, nl = s.nl, nc = nz + nd;
    // The stage-local variables first: R_ll must be positive definite (else the inertia is wrong),
    // and H on (z, vd) becomes H - C^T R_ll^-1 C, C = H(l, (z, vd)) (nonzero on the lc columns only).
    s.Hc = s.H.topLeftCorner(nc, nc);
    if (nl > 0) {
      s.Lllt.compute(s.H.bottomRightCorner(nl, nl));
      if (s.Lllt.info() != Eigen::Success) return false;
      const auto L = s.Lllt.matrixLLT();
      for (int i = 0; i < nl; ++i) {
        if (!(L(i, i) > 1e-150) || !std::isfinite(L(i, i))) return false;
      }
      const int nlc = static_cast<int>(s.lc.size());
      for (int a = 0; a < nlc; ++a) s.Cl.col(a) = s.H.block(nc, s.lc[static_cast<size_t>(a)], nl, 1);
      s.Yl = s.Cl;
      s.Lllt.matrixL().solveInPlace(s.Yl);
      s.Gl.noalias() = s.Yl.transpose() * s.Yl;
      for (int a = 0; a < nlc; ++a) {
        for (int b = 0; b < nlc; ++b) s.Hc(s.lc[static_cast<size_t>(a)], s.lc[static_cast<size_t>(b)]) -= s.Gl(a, b);
      }
      s.Wl = s.Yl;
      s.Lllt.matrixU().solveInPlace(s.Wl);
    }
    // Work matrices kept in the stage: same sizes every factorisation, so no allocation.
    Eigen::MatrixXd& Qt = s.Qt;
    Eigen::MatrixXd& Rt = s.Rt;
    Qt = s.Hc.topLeftCorner(nz, nz);
    s.St = s.Hc.bottomLeftCorner(nd, nz);
    Rt = s.Hc.bottomRightCorner(nd, nd);
    if (k < N_) {
      // A_k = -E_k^-1 Jc_z and B_k = -E_k^-1 Jc_vd (assemble() left -Jc in them; E_k^-1 applied
      // once per assemble(), as the Jacobian does not change between inertia trials).
      if (!(s.Ediag.cwiseAbs().minCoeff() > 1e-12) || !s.Ediag.allFinite()) return false;
      if (!s.e_applied) {
        solveE(s, &s.A);
        solveE(s, &s.B);
        s.e_applied = true;
      }
      const Eigen::MatrixXd& Pn = st_[static_cast<size_t>(k + 1)].P;
      const int p = s.split, q = nz - p;
      if (p > 0) {
        // A = [A_aa 0; A_ba A_bb]: P A and A^T P A without the zero block (A^T P A symmetric).
        s.PA.resize(Pn.rows(), nz);
        s.PA.leftCols(p).noalias() = Pn * s.A.leftCols(p);
        s.PA.rightCols(q).noalias() = Pn.rightCols(q) * s.A.bottomRightCorner(q, q);
        Qt.topLeftCorner(p, p).noalias() += s.A.leftCols(p).transpose() * s.PA.leftCols(p);
        Qt.bottomRows(q).noalias() += s.A.bottomRightCorner(q, q).transpose() * s.PA.bottomRows(q);
        Qt.topRightCorner(p, q) = Qt.bottomLeftCorner(q, p).transpose();
      } else {
        s.PA.noalias() = Pn * s.A;
        Qt.noalias() += s.A.transpose() * s.PA;
      }
      s.PB.noalias() = Pn * s.B;
      s.St.noalias() += s.B.transpose() * s.PA;
      Rt.noalias() += s.B.transpose() * s.PB;
    }
    if (nd > 0) {
      s.Rllt.compute(Rt);
      if (s.Rllt.info() != Eigen::Success) return false;
      const auto L = s.Rllt.matrixLLT();
      for (int i = 0; i < nd; ++i) {
        if (!(L(i, i) > 1e-150) || !std::isfinite(L(i, i))) return false;
      }
      // P = Q - S^T R^-1 S = Q - Y^T Y with Y = L^-1 S; K = -R^-1 S = -L^-T Y. Stage 0 has no free z
      // (x_0 is fixed): an empty K, not a solve with zero columns (Eigen's triangular solve then
      // binds a reference to the empty matrix's null data; UBSan, make sanitize).
      if (nz > 0) {
        s.Y = s.St;
        s.Rllt.matrixL().solveInPlace(s.Y);
        s.P = Qt;
        s.P.noalias() -= s.Y.transpose() * s.Y;
        s.K = -s.Y;
        s.Rllt.matrixU().solveInPlace(s.K);
      } else {
        s.K.resize(nd, 0);
        s.P = Qt;
      }
    } else {
      s.K.resize(0, nz);
      s.P = Qt;
    }
    for (int c = 0; c < s.P.cols(); ++c) {  // symmetrise in place
      for (int r = c + 1; r < s.P.rows(); ++r) s.P(r, c) = s.P(c, r) = 0.5 * (s.P(r, c) + s.P(c, r));
    }
    if (!s.P.allFinite()) return false;
  }
  // The banded part for the border's columns: X = K_band^-1 [G^T; 0] (no stage-row part: ry empty).
  // (Swapped with the stages' Xx, Xy: both keep their storage for the next factorisation.)
  std::vector<Eigen::MatrixXd>& rx = work_gt_;
  rx.resize(st_.size());
  for (size_t k = 0; k < st_.size(); ++k) rx[k] = st_[k].G.transpose();
  bandSolve(rx, {}, &work_xx_, &work_xy_, &border_work_);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(kNf, kNf);
  for (size_t k = 0; k < st_.size(); ++k) {
    std::swap(st_[k].Xx, work_xx_[k]);
    if (static_cast<int>(k) < N_) std::swap(st_[k].Xy, work_xy_[k]);
    M.noalias() += st_[k].G * st_[k].Xx;
  }
  // Border Schur complement S = [A, Gf^T; Gf, -M], A = Hff (with its diagonal): inertia (7, 7) when A
  // is positive definite and T = M + Gf A^-1 Gf^T is (Haynsworth: inertia(S) = inertia(A) +
  // inertia(-T)). An indefinite A is reported as wrong inertia (delta_w then makes it definite);
  // the information term is convex in F wherever P^-1 + F is positive definite.
  Allt_.compute(Hff_);
  if (Allt_.info() != Eigen::Success || !Hff_.allFinite()) return false;
  const Eigen::MatrixXd AiGt = Allt_.solve(Gf_.transpose());
  Eigen::MatrixXd T = 0.5 * (M + M.transpose());
  T.noalias() += Gf_ * AiGt;
  Tllt_.compute(0.5 * (T + T.transpose()));
  return Tllt_.info() == Eigen::Success && T.allFinite();
}

void StageKkt::solveE(const Stage& s, Eigen::MatrixXd* X) {
  // Forward substitution, rows in increasing order (Er is sorted by row).
  size_t e = 0;
  for (int r = 0; r < X->rows(); ++r) {
    for (; e < s.Er.size() && s.Er[e] == r; ++e) X->row(r) -= s.Ev[e] * X->row(s.Ec[e]);
    X->row(r) /= s.Ediag(r);
  }
}

void StageKkt::solveEt(const Stage& s, Eigen::MatrixXd* X) {
  // E^T is upper triangular: back substitution, rows in decreasing order.
  size_t e = s.Er.size();
  for (int r = static_cast<int>(X->rows()) - 1; r >= 0; --r) {
    X->row(r) /= s.Ediag(r);
    for (; e > 0 && s.Er[e - 1] == r; --e) X->row(s.Ec[e - 1]) -= s.Ev[e - 1] * X->row(r);
  }
}

void StageKkt::bandSolve(const std::vector<Eigen::MatrixXd>& rx, const std::vector<Eigen::MatrixXd>& ry,
                         std::vector<Eigen::MatrixXd>* dx, std::vector<Eigen::MatrixXd>* dy, BandWork* w) const {
  const size_t S = st_.size();
  const int cols = static_cast<int>(rx[0].cols());
  std::vector<Eigen::MatrixXd>& p = w->p;
  std::vector<Eigen::MatrixXd>& kf = w->kf;
  std::vector<Eigen::MatrixXd>& b = w->b;
  std::vector<Eigen::MatrixXd>& tl = w->tl;
  p.resize(S);
  kf.resize(S);
  b.resize(S);
  tl.resize(S);
  for (int k = N_; k >= 0; --k) {
    const Stage& s = st_[static_cast<size_t>(k)];
    const int nz = s.nz, nd = s.nd, nl = s.nl;
    const Eigen::MatrixXd& r = rx[static_cast<size_t>(k)];
    Eigen::MatrixXd& pk = p[static_cast<size_t>(k)];
    Eigen::MatrixXd& rt = w->rt;
    pk = -r.topRows(nz);
    rt = -r.middleRows(nz, nd);
    if (nl > 0) {
      // The stage-local rows: r_(z, vd) - C^T R_ll^-1 r_l is what the recursion solves.
      Eigen::MatrixXd& t = tl[static_cast<size_t>(k)];
      t = r.bottomRows(nl);
      s.Lllt.solveInPlace(t);
      w->corr.noalias() = s.Cl.transpose() * t;
      for (size_t a = 0; a < s.lc.size(); ++a) {
        const int i = s.lc[a];
        if (i < nz) {
          pk.row(i) += w->corr.row(static_cast<int>(a));
        } else {
          rt.row(i - nz) += w->corr.row(static_cast<int>(a));
        }
      }
    }
    if (k < N_) {
      Eigen::MatrixXd& h = w->h;
      h = p[static_cast<size_t>(k + 1)];
      if (!ry.empty()) {
        b[static_cast<size_t>(k)] = ry[static_cast<size_t>(k)];
        solveE(s, &b[static_cast<size_t>(k)]);
        h.noalias() += st_[static_cast<size_t>(k + 1)].P * b[static_cast<size_t>(k)];
      }
      const int sp = s.split, q = nz - sp;
      if (sp > 0) {
        pk.topRows(sp).noalias() += s.A.leftCols(sp).transpose() * h;
        pk.bottomRows(q).noalias() += s.A.bottomRightCorner(q, q).transpose() * h.bottomRows(q);
      } else {
        pk.noalias() += s.A.transpose() * h;
      }
      rt.noalias() += s.B.transpose() * h;
    }
    Eigen::MatrixXd& kfk = kf[static_cast<size_t>(k)];
    if (nd > 0) {
      kfk = rt;
      s.Rllt.solveInPlace(kfk);
      kfk = -kfk;
      pk.noalias() += s.St.transpose() * kfk;
    } else {
      kfk.resize(0, cols);
    }
  }
  dx->resize(S);
  dy->resize(S);
  Eigen::MatrixXd* dz = &w->dz[0];
  Eigen::MatrixXd* dzn = &w->dz[1];
  dz->setZero(st_[0].nz, cols);
  for (int k = 0; k <= N_; ++k) {
    const Stage& s = st_[static_cast<size_t>(k)];
    const int nz = s.nz, nd = s.nd, nl = s.nl;
    Eigen::MatrixXd& out = (*dx)[static_cast<size_t>(k)];
    out.resize(nz + s.nv, cols);
    out.topRows(nz) = *dz;
    out.middleRows(nz, nd) = kf[static_cast<size_t>(k)];
    if (nd > 0) out.middleRows(nz, nd).noalias() += s.K * *dz;
    if (nl > 0) {
      // The stage-local variables: R_ll^-1 (r_l - C d_(z, vd)).
      w->g.resize(static_cast<int>(s.lc.size()), cols);
      for (size_t a = 0; a < s.lc.size(); ++a) w->g.row(static_cast<int>(a)) = out.row(s.lc[a]);
      out.bottomRows(nl) = tl[static_cast<size_t>(k)];
      out.bottomRows(nl).noalias() -= s.Wl * w->g;
    }
    if (k < N_) {
      if (ry.empty()) {
        dzn->setZero(s.A.rows(), cols);
      } else {
        *dzn = b[static_cast<size_t>(k)];
      }
      const int sp = s.split, q = nz - sp;
      if (sp > 0) {
        dzn->noalias() += s.A.leftCols(sp) * dz->topRows(sp);
        dzn->bottomRows(q).noalias() += s.A.bottomRightCorner(q, q) * dz->bottomRows(q);
      } else {
        dzn->noalias() += s.A * *dz;
      }
      dzn->noalias() += s.B * out.middleRows(nz, nd);
      // Multipliers of the stage rows: mu_k = -(P_{k+1} dz_{k+1} + p_{k+1}), dy_k = E_k^-T mu_k.
      Eigen::MatrixXd& mu = (*dy)[static_cast<size_t>(k)];
      mu = -p[static_cast<size_t>(k + 1)];
      mu.noalias() -= st_[static_cast<size_t>(k + 1)].P * *dzn;
      solveEt(s, &mu);
      std::swap(dz, dzn);
    }
  }
}

void StageKkt::solve(const Eigen::VectorXd& rx, const Eigen::VectorXd& ry, Eigen::VectorXd* dx,
                     Eigen::VectorXd* dy) const {
  for (size_t k = 0; k < st_.size(); ++k) {
    const Stage& s = st_[k];
    rx1_[k].resize(s.nz + s.nv, 1);
    for (size_t l = 0; l < s.var.size(); ++l) rx1_[k](static_cast<int>(l), 0) = rx(s.var[l]);
    if (static_cast<int>(k) < N_) {
      ry1_[k] = ry.segment(static_cast<int>(k) * rows_per_stage_, rows_per_stage_);
    }
  }
  bandSolve(rx1_, ry1_, &dx1_, &dy1_, &solve_work_);
  Eigen::VectorXd rb(2 * kNf);
  rb.head(kNf) = rx.segment(fisher_var_, kNf);
  rb.tail(kNf) = ry.segment(fisher_row_, kNf);
  for (size_t k = 0; k < st_.size(); ++k) rb.tail(kNf).noalias() -= st_[k].G * dx1_[k].col(0);
  // [A, Gf^T; Gf, -M] (df, dyf) = (r1, r2): T dyf = Gf A^-1 r1 - r2, df = A^-1 (r1 - Gf^T dyf).
  const Eigen::VectorXd r1 = rb.head(kNf);
  const Eigen::VectorXd dyf = Tllt_.solve(Gf_ * Allt_.solve(r1) - rb.tail(kNf));
  const Eigen::VectorXd df = Allt_.solve(r1 - Gf_.transpose() * dyf);
  dx->setZero(n_);
  dy->setZero(m_);
  for (size_t k = 0; k < st_.size(); ++k) {
    const Stage& s = st_[k];
    const Eigen::VectorXd xk = dx1_[k].col(0) - s.Xx * dyf;
    for (size_t l = 0; l < s.var.size(); ++l) (*dx)(s.var[l]) = xk(static_cast<int>(l));
    if (static_cast<int>(k) < N_) {
      dy->segment(static_cast<int>(k) * rows_per_stage_, rows_per_stage_) = dy1_[k].col(0) - s.Xy * dyf;
    }
  }
  dx->segment(fisher_var_, kNf) = df;
  dy->segment(fisher_row_, kNf) = dyf;
}

}  // namespace local_planner
}  // namespace rattle
