#pragma once
/// \file
/// The planner's nonlinear program: its variable layout and plain evaluations of the objective, the
/// constraints and their exact first and second derivatives (planner_nlp.cpp: data, functions and
/// bounds; planner_nlp_derivatives.cpp: Jacobian and Hessian). Solver-independent: the Ipopt
/// session (ipopt_session.h) solves it; public so that the derivative tests evaluate it directly.
///
/// Variables: per stage k = 0..N a block [x_k (13), S_w,k (9), S_phi,k (9), w_k (3), u_k (6)]
/// (information states of information.h; x_0, the information states at k = 0 (zero) and u_N are
/// fixed through equal bounds); then the 7 scaled Fisher entries f of the whole plan
/// (F_p = s_p f_p); then one separating direction n_kj (3) per stage k = 1..N and obstacle j.
/// Constraints: per stage k < N the dynamics x_{k+1} - rk4Step(x_k, u_k) = 0 (13), the attitude
/// information recursion (S_w, S_phi)_{k+1} - Psi_k(omega_k, tau_k, S_w,k, S_phi,k) = 0 (18) and
/// the velocity one w_{k+1} - a_k w_k - b_k (v_{k+1} - v_k) = 0 (3); then the Fisher definition
/// f - sum_k dF_k / s = 0 (7 rows, one dense border); per (k, j) the separation
/// n^T (r_k - c) - sqrt(n^T Q n + eps^2) >= rho and |n|^2 <= 1; last, per stage k < N, the
/// executable world force: R(q_k) F_k inside the box force_max_world (3 rows, kWorldBox) or
/// |F_k|^2 <= min(force_max_world)^2 (1 row, kBall), none for kNone.
/// The Fisher total is one border of 7 variables and 7 rows rather than 7 running sums carried in
/// every stage, which keeps the stage coupling (what the sparse factorisation has to eliminate per
/// stage) at the states themselves.
#include <cmath>
#include <vector>

#include "rattle/local_planner/dual.h"
#include "rattle/local_planner/fork_join.h"
#include "rattle/local_planner/information.h"
#include "rattle/local_planner/settings.h"
#include "rattle/local_planner/stage_model.h"
#include "rattle/model/types.h"

namespace rattle {
namespace local_planner {

using model::Mat3;
using model::State;

struct NlpProblem {
  int N{40};
  double dt{0.3};
  State x0{State::Zero()};
  Theta theta{Theta::Ones()};
  std::vector<State> reference;  ///< N+1 reference states
  Eigen::Matrix<double, 13, 1> q_stage{Eigen::Matrix<double, 13, 1>::Zero()};
  Eigen::Matrix<double, 13, 1> q_terminal{Eigen::Matrix<double, 13, 1>::Zero()};
  model::Input r_input{model::Input::Ones()};
  InformationCost information;
  FisherModel fisher_model;
  FisherVec fisher_scale{FisherVec::Ones()};  ///< s_p
  struct Obstacle {
    Vec3 center_world{Vec3::Zero()};
    Mat3 shape{Mat3::Identity()};  ///< Q = R diag(a)^2 R^T
  };
  std::vector<Obstacle> obstacles;
  double clearance{0.15};  ///< rho: robot radius + margins (m)
  /// Optional per-node rho_k, k = 0..N (N + 1 entries, entry 0 unused): replaces `clearance` at
  /// node k (start-state-aware clearance). Empty: `clearance` at every node.
  std::vector<double> clearance_per_node;
  /// Optional per-node position bounds, k = 0..N (N + 1 entries each, entry 0 unused): replace
  /// position_min / position_max at node k. Empty: the constant bounds.
  std::vector<Vec3> position_min_per_node, position_max_per_node;
  /// Node k's clearance and position bounds: the per-node entry when given, else the constant.
  double clearanceAt(int k) const {
    return clearance_per_node.empty() ? clearance : clearance_per_node[static_cast<size_t>(k)];
  }
  const Vec3& positionMinAt(int k) const {
    return position_min_per_node.empty() ? position_min : position_min_per_node[static_cast<size_t>(k)];
  }
  const Vec3& positionMaxAt(int k) const {
    return position_max_per_node.empty() ? position_max : position_max_per_node[static_cast<size_t>(k)];
  }
  double support_epsilon{1e-3};
  /// Terminal braking (m/s^2; 0: off). When > 0, node N's separation row of obstacle j also
  /// subtracts the depth that braking at this deceleration needs to stop the approach along the
  /// fixed unit normal terminal_brake_normal[j], brakeTerm(normal^T v_N).psi / (2 terminal_brake_accel):
  /// the plan ends where it can still stop outside the clearance, so the next plan, which starts
  /// there, needs no start-aware relaxation (recursive feasibility). The normals are data, not the
  /// row's separating direction n: the row stays concave in (n, r, v), with no n-v coupling.
  double terminal_brake_accel{0.0};
  std::vector<Vec3> terminal_brake_normal;  ///< one unit vector per obstacle when braking is on
  Vec3 position_min{Vec3::Constant(-1e19)}, position_max{Vec3::Constant(1e19)};
  Vec3 velocity_max{Vec3::Constant(1e19)}, omega_max{Vec3::Constant(1e19)};
  Vec3 force_max{Vec3::Constant(0.15)}, torque_max{Vec3::Constant(0.015)};  ///< body boxes (variable bounds)
  /// Executable world force limit per world axis (N) and how it is imposed (see the file comment).
  WorldForceConstraint force_constraint{WorldForceConstraint::kNone};
  Vec3 force_max_world{Vec3::Constant(1e19)};
  /// Ranges for Ipopt's variable scaling (the settings' limits; not widened by x_0, so that a
  /// re-solved structure keeps valid scaling).
  Vec3 velocity_scale{Vec3::Constant(0.1)}, omega_scale{Vec3::Constant(0.1745)};
};

/// Smoothing speed of brakeTerm (m/s): at most delta^2 / 4 of extra squared speed (conservative).
constexpr double kBrakeSpeedSmoothing = 1e-3;

/// The terminal braking term of the approach rate w = u^T v (m/s, u the obstacle's braking normal,
/// negative when approaching) and its first two derivatives in w: psi = h(w)^2 with
/// h(w) = (w - sqrt(w^2 + delta^2)) / 2, a smooth min(0, w) that is never above it, so
/// psi >= min(0, w)^2 (the squared approach speed).
struct BrakeTerm {
  double psi{0.0}, d1{0.0}, d2{0.0};
};
inline BrakeTerm brakeTerm(double w, double delta = kBrakeSpeedSmoothing) {
  const double s = std::sqrt(w * w + delta * delta);
  const double h = 0.5 * (w - s), h1 = 0.5 * (1.0 - w / s), h2 = -0.5 * delta * delta / (s * s * s);
  BrakeTerm b;
  b.psi = h * h;
  b.d1 = 2.0 * h * h1;
  b.d2 = 2.0 * (h1 * h1 + h * h2);
  return b;
}

/// A primal-dual point of the NLP: w (numVariables()), the bound multipliers z_L, z_U (same size) and
/// the constraint multipliers lambda (numConstraints()); has_multipliers false: w alone.
struct PrimalDual {
  Eigen::VectorXd w, zl, zu, lambda;
  bool has_multipliers{false};
};

/// The forward passes of one stage's nonlinear steps (planner_nlp_derivatives.cpp): the stage
/// points of the rigid-body step in duals seeded on (q, omega, F, tau) and those of the attitude
/// information step seeded on (omega, tau), at the stage block `block`. PlannerNlp::jacobian()
/// writes them; hessian() reuses them when its block is bit for bit the same (the solvers evaluate
/// the Jacobian and then the Hessian at every iterate), else computes them again.
struct StageForward {
  static constexpr int kBlockSize = model::kNx + kNinfo + model::kNu;
  bool valid{false};
  double block[kBlockSize]{};
  Dual<model::kNx, false> rigid[4][model::kNx];
  Dual<6, false> info[4][kNz];
};

class PlannerNlp {
 public:
  // Layout of a stage block k: the state x_k, its information states, the input u_k.
  static constexpr int kS = model::kNx;       ///< offset of S_w (the information states start here, kNinfo of them)
  static constexpr int kP = kS + 9;           ///< offset of S_phi in a block
  static constexpr int kW = kP + 9;           ///< offset of w (velocity information state) in a block
  static constexpr int kU = kS + kNinfo;      ///< offset of u in a block
  static constexpr int kBlock = kU + model::kNu;
  /// Equality rows per stage: dynamics (kNx), attitude information (18) and velocity information (3).
  static constexpr int kRowsPerStage = model::kNx + kNinfo;
  static_assert(kW + 3 == kU, "information states: S_w (9), S_phi (9), w (3)");
  static_assert(kBlock == StageForward::kBlockSize, "StageForward holds one block");

  explicit PlannerNlp(const NlpProblem& p);
  /// True when `p` has the layout of the current problem (same N, number of obstacles and world
  /// force constraint), so that setProblem() can replace it and a solver can reuse the structure.
  bool sameLayout(const NlpProblem& p) const;
  /// Replaces the problem data (same layout required).
  void setProblem(const NlpProblem& p);

  int numVariables() const { return n_; }
  /// Number of variables of the NLP that `p` would give.
  static int numVariablesFor(const NlpProblem& p) {
    return (p.N + 1) * kBlock + kNf + 3 * p.N * static_cast<int>(p.obstacles.size());
  }
  int numConstraints() const { return m_; }
  int blockIndex(int k) const { return k * kBlock; }
  /// The scaled Fisher entries of the whole plan, f.
  int fisherIndex() const { return (p_.N + 1) * kBlock; }
  int normalIndex(int k, int j) const { return fisherIndex() + kNf + ((k - 1) * nobs_ + j) * 3; }
  /// First of the 7 Fisher definition rows.
  int fisherRow() const { return kRowsPerStage * p_.N; }
  int obstacleRow(int k, int j) const { return fisherRow() + kNf + 2 * ((k - 1) * nobs_ + j); }
  /// The separation of position r from obstacle j along direction n, n^T (r - c) - sqrt(n^T Q n + eps^2):
  /// the value of obstacle row (k, j), which must be at least the clearance.
  double separation(int j, const Vec3& n, const Vec3& r) const {
    const auto& ob = p_.obstacles[static_cast<size_t>(j)];
    return n.dot(r - ob.center_world) - std::sqrt(n.dot(ob.shape * n) + p_.support_epsilon * p_.support_epsilon);
  }
  /// True when node k's separation rows carry the terminal braking term (k = N, braking on).
  bool brakingNode(int k) const { return k == p_.N && p_.terminal_brake_accel > 0.0; }
  /// The terminal braking term of obstacle j at velocity v: brakeTerm(normal_j^T v) with its
  /// derivatives scaled by 1 / (2 a_b), so psi is the depth subtracted from node N's separation.
  BrakeTerm brakingDepth(int j, const Vec3& v) const {
    BrakeTerm b = brakeTerm(p_.terminal_brake_normal[static_cast<size_t>(j)].dot(v));
    const double scale = 1.0 / (2.0 * p_.terminal_brake_accel);
    b.psi *= scale;
    b.d1 *= scale;
    b.d2 *= scale;
    return b;
  }
  /// The value of obstacle row (k, j) at direction n, position r and velocity v of node k: the
  /// separation, less the braking depth at the braking node.
  double separationRow(int k, int j, const Vec3& n, const Vec3& r, const Vec3& v) const {
    return brakingNode(k) ? separation(j, n, r) - brakingDepth(j, v).psi : separation(j, n, r);
  }
  /// Rows of the world force constraint per stage (3, 1 or 0) and the first row of stage k < N.
  static int forceRowsPerStage(WorldForceConstraint c) {
    return c == WorldForceConstraint::kWorldBox ? 3 : c == WorldForceConstraint::kBall ? 1 : 0;
  }
  int forceRow(int k) const { return fisherRow() + kNf + 2 * p_.N * nobs_ + forceRowsPerStage(p_.force_constraint) * k; }
  /// Terminal braking for the world bounds (braking on): 6 rows after the force rows, for axis i
  /// row 2i: r_N,i + psi(-v_N,i) / (2 a_b) <= node N's upper bound (where braking at a_b stops an
  /// outward motion), row 2i + 1: r_N,i - psi(v_N,i) / (2 a_b) >= its lower bound; each concave
  /// (resp. convex) in v, like the obstacles' braking term.
  static constexpr int kBoundBrakeRows = 6;
  int boundBrakeRow() const { return forceRow(p_.N); }
  int numBoundBrakeRows() const { return p_.terminal_brake_accel > 0.0 ? kBoundBrakeRows : 0; }
  /// The value of bound braking row q (0..5) at node N's position r and velocity v, with its
  /// derivative and second derivative in v_i (i = q / 2).
  BrakeTerm boundBrakeTerm(int q, double v_i) const {
    const double scale = 1.0 / (2.0 * p_.terminal_brake_accel);
    BrakeTerm b = brakeTerm(q % 2 == 0 ? -v_i : v_i);
    // Upper: + psi(-v): d/dv = -psi', d2 = psi''. Lower: - psi(v): d/dv = -psi', d2 = -psi''.
    if (q % 2 == 0) return BrakeTerm{b.psi * scale, -b.d1 * scale, b.d2 * scale};
    return BrakeTerm{-b.psi * scale, -b.d1 * scale, -b.d2 * scale};
  }
  int numObstacles() const { return nobs_; }
  const NlpProblem& problem() const { return p_; }

  // Plain evaluations of the NLP functions at w (size numVariables()).
  double objective(const double* w) const;
  void objectiveGradient(const double* w, double* grad) const;
  void constraints(const double* w, double* c) const;
  /// Structure when values == nullptr (rows/cols filled), else values only. Returns nnz. With `fj`
  /// (values only), half of the stages on its helper thread (the same values).
  int jacobian(const double* w, int* rows, int* cols, double* values, ForkJoin* fj = nullptr) const;
  /// Hessian of sigma f + lambda^T c, lower triangle. Returns nnz. `fj` as for jacobian().
  int hessian(const double* w, double sigma, const double* lambda, int* rows, int* cols, double* values,
              ForkJoin* fj = nullptr) const;
  void variableBounds(double* lo, double* hi) const;
  void constraintBounds(double* lo, double* hi) const;
  /// Ipopt variable scaling d (scaled variable = d w): the inverse of each variable's range
  /// (velocity, rate and input bounds; a characteristic sensitivity for S), 1 elsewhere. Each
  /// equality row is scaled like the variable it defines, so its identity entry stays 1.
  void variableScaling(double* d) const;
  /// Row scaling for the variable scaling d: each stage's equality rows like the variables they
  /// define, the world force rows in units of their limit, 1 elsewhere.
  void constraintScaling(const double* d, double* g) const;
  int jacobianNonzeros() const { return nnz_jac_; }
  int hessianNonzeros() const { return nnz_h_; }
  /// Largest violation of constraints and variable bounds at w.
  double maxViolation(const double* w) const;

 private:
  FisherVec fisherIncrement(const double* w, int k) const;  ///< unscaled dF_k(u_k, S_{k+1})
  /// The bodies of jacobian() and hessian() for one kind of output (values or structure; w and
  /// lambda are null for the structure), planner_nlp_derivatives.cpp: the stage rows of stages
  /// [k0, k1) (jac_per_stage_ entries each, first in the Jacobian's order) and the other rows; the
  /// blocks [k0, k1) (hess_per_block_ entries each, first in the Hessian's order) and the rest.
  template <class Sink>
  void jacobianStages(const double* w, int k0, int k1, Sink& sink) const;
  template <class Sink>
  void jacobianOther(const double* w, Sink& sink) const;
  template <class Sink>
  void hessianBlocks(const double* w, double sigma, const double* lambda, int k0, int k1, Sink& sink) const;
  template <class Sink>
  void hessianOther(const double* w, double sigma, const double* lambda, Sink& sink) const;
  int stageJacobianEntries() const;  ///< entries per stage of jacobianStages (checked equal for all)
  int blockHessianEntries() const;   ///< entries per block of hessianBlocks (checked equal for all)
  int jac_per_stage_{0};
  int hess_per_block_{0};
  /// The forward passes of stage k < N at w: forward_[k], computed again unless it holds them.
  const StageForward& stageForward(int k, const double* w) const;
  NlpProblem p_;
  int nobs_{0};
  int n_{0};
  int m_{0};
  int nnz_jac_{0};
  int nnz_h_{0};
  double inv_mass_{1.0};
  double inertia_[3]{1.0, 1.0, 1.0};
  mutable std::vector<double> scratch_c_;
  /// Per stage k < N (sized and invalidated by setProblem()). One PlannerNlp is not safe for
  /// concurrent calls (like scratch_c_); inside one jacobian() or hessian() with a ForkJoin the two
  /// threads take disjoint stages, so each entry has one thread.
  mutable std::vector<StageForward> forward_;
  std::vector<double> scratch_gl_, scratch_gu_, scratch_xl_, scratch_xu_;
};

}  // namespace local_planner
}  // namespace rattle
