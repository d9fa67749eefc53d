#pragma once
/// \file
/// The Newton (KKT) system of PlannerNlp solved with its structure, for the structured interior-point
/// solver (structured_solver.h):
/// \f[ \begin{bmatrix} \bar H & J_E^\top \\ J_E & 0 \end{bmatrix}
///     \begin{bmatrix} \Delta x \\ \Delta y \end{bmatrix} = \begin{bmatrix} r_x \\ r_y \end{bmatrix},\qquad
///     \bar H = H + \Sigma_x + \delta_w I + J_I^\top (\Sigma_s + \delta_w) J_I \f]
/// (the inequality rows J_I, with their slacks eliminated, enter the primal block). The variables
/// are grouped per stage k = 0..N into the state-like part z_k (x_k, S_w, S_phi, w: the variables
/// the stage equality rows define) and the stage-local part v_k (u_k and the separating directions
/// n_kj: the "controls"); the 7 Fisher entries f and the 7 Fisher definition rows are the border.
/// The stage equality rows k give z_{k+1} = A_k z_k + B_k v_k + b_k (their z_{k+1} block E_k is
/// invertible), so the banded part is solved by a Riccati recursion over the stages (backward:
/// cost-to-go P_k; forward: the step), and the border by a Schur complement (the banded part solved
/// for the border's 7 columns, then a dense 14 x 14 system). The stage-local variables that enter
/// no stage or Fisher row (the separating directions) are eliminated inside their stage before the
/// recursion (a Schur complement on their block R_ll), so that the recursion's controls are the
/// inputs alone; and the recursion skips A_k's structurally zero block (the rigid-body step does not
/// depend on the information states).
///
/// Inertia: the system has the inertia an interior-point method needs (n positive, m negative
/// eigenvalues) iff every stage's reduced Hessian R_k + B_k^T P_{k+1} B_k is positive definite
/// (Cholesky succeeds; checked as R_ll and then the Schur complement of R_ll in it, Haynsworth) and the 14 x 14 border Schur complement has 7 positive and 7 negative
/// eigenvalues (Haynsworth; checked as two 7 x 7 Cholesky factorisations, see factor()).
/// factor() reports whether it has; the caller then adds delta_w.
///
/// Requirements on the layout (checked when built; std::invalid_argument otherwise): fixed
/// variables are the whole z_0 and any stage-local ones; every Hessian entry is inside one stage
/// (or inside the border); every inequality row's entries are inside one stage; E_k is lower
/// triangular.
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "rattle/local_planner/planner_nlp.h"

namespace rattle {
namespace local_planner {

class StageKkt {
 public:
  /// `fixed[i]`: variable i is fixed (not a variable of the system). `jrows`/`jcols`, `hrows`/`hcols`:
  /// the Jacobian's and the (lower-triangle) Hessian's structure as PlannerNlp gives it; `equality[r]`:
  /// row r is an equality row.
  StageKkt(const PlannerNlp& nlp, const std::vector<char>& fixed, const std::vector<char>& equality,
           const std::vector<int>& jrows, const std::vector<int>& jcols, const std::vector<int>& hrows,
           const std::vector<int>& hcols);

  /// Loads the matrix: Hessian values (PlannerNlp's order; nullptr: a zero Hessian), Jacobian values,
  /// the primal diagonal `diag_x` (size n; delta included by the caller; ignored on fixed variables)
  /// and the inequality rows' weights `diag_s` (size m, used on inequality rows only).
  void assemble(const double* hvalues, const double* jvalues, const Eigen::VectorXd& diag_x,
                const Eigen::VectorXd& diag_s);
  /// True when, in every stage, the assembled matrix restricted to the variables with mask[i] != 0
  /// is positive definite (or empty).
  bool definiteOn(const std::vector<char>& mask) const;
  /// Factorises; true when the inertia is right (false also when a stage's E_k is singular).
  bool factor();
  /// Solves for (rx (n), ry (m)): dx (n; 0 at fixed variables) and dy (m; equality rows only,
  /// 0 elsewhere). Only after a successful factor().
  void solve(const Eigen::VectorXd& rx, const Eigen::VectorXd& ry, Eigen::VectorXd* dx, Eigen::VectorXd* dy) const;

  int numStages() const { return static_cast<int>(st_.size()); }

 private:
  struct Stage {
    /// Global variable of each local index: z part (nz), then the controls that enter a stage or
    /// Fisher row (nd), then the stage-local ones that enter neither (nl: the separating directions,
    /// coupled to the rest of the stage through the Hessian and the inequality rows only).
    std::vector<int> var;
    int nz{0}, nv{0}, nd{0}, nl{0};  ///< nv = nd + nl
    Eigen::MatrixXd H;     ///< (nz + nv)^2: [Q S^T; S R]
    Eigen::MatrixXd G;     ///< Fisher rows: 7 x (nz + nv) (zero on the nl columns)
    /// A_k's structurally zero top-right block: z_{k+1}'s first `split` entries depend on z_k's first
    /// `split` only (the rigid-body state does not depend on the information states); 0: none.
    int split{0};
    /// The (z, vd) local indices that the stage-local variables couple to (Hessian or inequality rows).
    std::vector<int> lc;
    // Factorisation.
    Eigen::LLT<Eigen::MatrixXd> Lllt;  ///< R_ll, the stage-local block
    Eigen::MatrixXd Cl, Yl, Wl, Gl;    ///< C = H(l, lc); Y = L_ll^-1 C; W = R_ll^-1 C; Y^T Y
    Eigen::MatrixXd Hc;                ///< (nz + nd)^2: H on (z, vd) with the stage-local variables eliminated
    // The stage rows k < N: Jc_k on (z_k, vd_k) and E_k on z_{k+1} (the stage-local variables are
    // in none). E_k is lower triangular (structurally; checked when built): its diagonal and its
    // strictly lower entries, solved by sparse substitution.
    std::vector<int> Er, Ec;    ///< E_k's strictly lower structural entries (row-major order)
    std::vector<double> Ev;
    Eigen::VectorXd Ediag;
    /// z_{k+1} = A z_k + B vd_k + b_k: A = -E^-1 Jc_z, B = -E^-1 Jc_vd (assemble() writes -Jc,
    /// the first factor() after it applies E^-1).
    Eigen::MatrixXd A, B;
    bool e_applied{false};  ///< E_k^-1 applied to A, B since the last assemble()
    Eigen::MatrixXd P;     ///< cost-to-go Hessian of z_k
    Eigen::MatrixXd St;    ///< nd x nz
    Eigen::MatrixXd K;     ///< nd x nz feedback
    Eigen::LLT<Eigen::MatrixXd> Rllt;
    Eigen::MatrixXd Xx, Xy;  ///< the banded part's solution for the border's 7 columns (primal, stage rows)
    Eigen::MatrixXd Qt, Rt, PA, PB, Y;  ///< factor()'s work matrices (kept: no allocation per factorisation)
  };
  struct IneqRow {
    int row{0};
    int stage{0};
    std::vector<int> local;  ///< local variable per entry
    std::vector<int> nz;     ///< Jacobian nonzero per entry
  };
  /// E_k^-1 X and E_k^-T X in place.
  static void solveE(const Stage& s, Eigen::MatrixXd* X);
  static void solveEt(const Stage& s, Eigen::MatrixXd* X);
  /// bandSolve()'s work matrices. One set per kind of call (the border's 7 columns in factor(),
  /// one column in solve()), so that their sizes stay and nothing is allocated call after call.
  struct BandWork {
    std::vector<Eigen::MatrixXd> p, kf, b, tl;  ///< per stage: p_k, the feed-forward kf_k, E_k^-1 ry_k, R_ll^-1 r_l
    Eigen::MatrixXd rt, h, corr, g, dz[2];
  };
  /// Solves the banded part for `cols` right-hand sides: rx per stage (nz + nv rows), ry per stage
  /// rows (34 rows, stages k < N; empty: all zero); returns dx per stage and, for the stage rows, dy.
  void bandSolve(const std::vector<Eigen::MatrixXd>& rx, const std::vector<Eigen::MatrixXd>& ry,
                 std::vector<Eigen::MatrixXd>* dx, std::vector<Eigen::MatrixXd>* dy, BandWork* w) const;

  int n_{0}, m_{0}, N_{0}, rows_per_stage_{0}, fisher_row_{0}, fisher_var_{0};
  std::vector<Stage> st_;
  std::vector<int> var_stage_;  ///< -1 fixed, -2 border (f), else the stage
  std::vector<int> var_local_;
  // Scatter maps: destination (stage, flat index) per nonzero; stage -1: skip; -2: border matrices.
  struct Dst {
    int where{-1};   ///< -1 skip, -2 border Hff / Gf, -3 inequality row, else stage
    int mat{0};      ///< which matrix (kMat* in stage_kkt.cpp)
    int flat{0};     ///< column-major index
    int mirror{-1};  ///< H only: the transposed entry (or -1)
  };
  std::vector<Dst> hdst_, jdst_;
  std::vector<IneqRow> ineq_;
  Eigen::MatrixXd Hff_, Gf_;  ///< 7 x 7 each
  std::vector<int> fixed_index_;
  // Border factorisation.
  Eigen::LLT<Eigen::MatrixXd> Allt_;  ///< the f block A = Hff + its diagonal
  Eigen::LLT<Eigen::MatrixXd> Tllt_;  ///< T = M + Gf A^-1 Gf^T
  const double* jvalues_{nullptr};
  mutable std::vector<Eigen::MatrixXd> rx1_, ry1_, dx1_, dy1_;
  BandWork border_work_;             ///< factor()'s band solve
  mutable BandWork solve_work_;      ///< solve()'s
  std::vector<Eigen::MatrixXd> work_gt_, work_xx_, work_xy_;  ///< factor(): the border's columns
};

}  // namespace local_planner
}  // namespace rattle
