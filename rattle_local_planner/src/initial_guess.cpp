#include "rattle/local_planner/initial_guess.h"

#include <algorithm>
#include <cmath>

#include "rattle/local_planner/start_aware.h"
#include "rattle/local_planner/stage_model.h"
#include "rattle/model/limits.h"
#include "rattle/model/rigid_body.h"

namespace rattle {
namespace local_planner {

using model::Input;

namespace {

constexpr int kB = PlannerNlp::kBlock;
constexpr int kU = PlannerNlp::kU;
constexpr int kS = PlannerNlp::kS;

/// Saturated PD wrench towards a reference state (cold-start guess only).
Input trackingInput(const State& x, const State& ref, const Theta& theta, const Vec3& f_max, const Vec3& tau_max) {
  // Chosen on the bench's cold starts with the excitation below: fewer iterations than 0.05 / 0.45
  // and than stiffer gains (about 8 % and 10-15 % when chosen; today's counts: README, "Measured").
  constexpr double kP = 0.2;  // 1/s^2: natural frequency about 0.45 rad/s
  constexpr double kD = 0.9;  // 1/s: critical damping
  const Eigen::Quaterniond q = model::quatFromState(x);
  const Vec3 a_world = kP * (ref.segment<3>(model::kPos) - x.segment<3>(model::kPos)) +
                       kD * (ref.segment<3>(model::kVel) - x.segment<3>(model::kVel));
  Input u;
  u.head<3>() = (q.conjugate() * (theta(0) * a_world)).cwiseMax(-f_max).cwiseMin(f_max);
  Eigen::Quaterniond e = model::quatFromState(ref).conjugate() * q;
  const Vec3 err = e.w() >= 0.0 ? Vec3(e.vec()) : Vec3(-e.vec());
  const Vec3 alpha = -2.0 * kP * err - kD * x.segment<3>(model::kOmega);
  u.tail<3>() = theta.tail<3>().cwiseProduct(alpha).cwiseMax(-tau_max).cwiseMin(tau_max);
  return u;
}

/// Scales a guessed body force at attitude x into the executable world limit of p.
void intoWorldLimit(const NlpProblem& p, const State& x, Input* u) {
  Vec3 f = u->head<3>();
  if (p.force_constraint == WorldForceConstraint::kWorldBox) {
    const Vec3 fw = model::quatFromState(x).normalized() * f;
    const double ratio = (fw.cwiseAbs().array() / p.force_max_world.array()).maxCoeff();
    if (ratio > 1.0) f /= ratio;
  } else if (p.force_constraint == WorldForceConstraint::kBall) {
    const double rad = model::forceBallRadius(p.force_max_world);
    if (f.norm() > rad) f *= rad / f.norm();
  }
  u->head<3>() = f;
}

/// The cold guess's excitation: body forces alternating in sign every step (mass information),
/// optionally under a sin(pi t / T) envelope, and torques sin(2 pi t / period) on every axis
/// (inertia information).
struct Excitation {
  double force_amp{0.0};
  double torque_amp{0.0};
  double period_s{1.0};
  bool envelope{false};
};

/// The previous solution's blocks shifted by `shift` (the tail held at rest), or zeros (cold).
Eigen::VectorXd shiftedBlocks(const PlannerNlp& nlp, const WarmStart* warm, int shift) {
  const int N = nlp.problem().N;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(nlp.numVariables());
  for (int k = 0; k <= N; ++k) {
    const int b = nlp.blockIndex(k);
    if (shift >= 0 && k + shift <= N) {
      w.segment(b, kB) = warm->point.w.segment(nlp.blockIndex(k + shift), kB);
    } else if (shift >= 0) {
      w.segment(b, kB) = warm->point.w.segment(nlp.blockIndex(N), kB);
      w.segment<3>(b + model::kVel).setZero();
      w.segment<3>(b + model::kOmega).setZero();
    }
    if (k + shift >= N) w.segment<model::kNu>(b + kU).setZero();
  }
  return w;
}

/// Rolls the dynamics out from the actual state so that the guess satisfies them: with the
/// shifted inputs of `w_shifted` (warm), or the saturated PD tracker where there are none (cold,
/// warm tail), plus the excitation (cold only). Sensitivities and the Fisher total follow from the
/// rolled-out guess. Returns its merit: the objective plus a penalty on exceeded velocity and rate
/// bounds.
double rollOut(const PlannerNlp& nlp, const Eigen::VectorXd& w_shifted, int shift, const Excitation& ex,
               Eigen::VectorXd* w_out) {
  const NlpProblem& p = nlp.problem();
  const int N = p.N;
  const double dt = p.dt;
  Eigen::VectorXd& w = *w_out;
  w = w_shifted;
  State xk = p.x0;
  const Vec3 dir = Vec3::Ones() / std::sqrt(3.0);
  for (int k = 0; k <= N; ++k) {
    w.segment<model::kNx>(nlp.blockIndex(k)) = xk;
    if (k == N) break;
    Input uk = w.segment<model::kNu>(nlp.blockIndex(k) + kU);
    if (shift < 0 || k + shift >= N) {
      uk = trackingInput(xk, p.reference[static_cast<size_t>(k + 1)], p.theta, p.force_max, p.torque_max);
      if (shift < 0) {
        const double env = ex.envelope ? std::sin(M_PI * (k + 0.5) / N) : 1.0;
        const double sgn = ((k % 2 == 0) ? 1.0 : -1.0) * env;
        const double ph = env * std::sin(2.0 * M_PI * (k + 0.5) * dt / ex.period_s);
        uk.head<3>() = (uk.head<3>() + sgn * ex.force_amp * dir).cwiseMax(-p.force_max).cwiseMin(p.force_max);
        uk.tail<3>() =
            (uk.tail<3>() + ph * ex.torque_amp * Vec3::Ones()).cwiseMax(-p.torque_max).cwiseMin(p.torque_max);
      }
      intoWorldLimit(p, xk, &uk);
    }
    w.segment<model::kNu>(nlp.blockIndex(k) + kU) = uk;
    xk = model::rk4Step(xk, uk, p.theta, dt);
  }
  w.segment<model::kNx>(nlp.blockIndex(0)) = p.x0;
  w.segment<model::kNu>(nlp.blockIndex(N) + kU).setZero();
  w.segment<kNinfo>(nlp.blockIndex(0) + kS).setZero();
  for (int k = 0; k < N; ++k) {
    const int b = nlp.blockIndex(k), bn = nlp.blockIndex(k + 1);
    w.segment<kNinfo>(bn + kS) =
        informationStep(p.fisher_model, k, w.segment<model::kNx>(b), w.segment<model::kNx>(bn),
                        w.segment<model::kNu>(b + kU), p.theta, dt, w.segment<kNinfo>(b + kS));
  }
  std::vector<double> c(static_cast<size_t>(nlp.numConstraints()));
  w.segment<kNf>(nlp.fisherIndex()).setZero();
  nlp.constraints(w.data(), c.data());
  for (int q = 0; q < kNf; ++q) w(nlp.fisherIndex() + q) = -c[static_cast<size_t>(nlp.fisherRow() + q)];
  double pen = 0.0;
  for (int k = 1; k <= N; ++k) {
    const int b = nlp.blockIndex(k);
    for (int i = 0; i < 3; ++i) {
      pen += std::pow(std::max(0.0, std::abs(w(b + model::kVel + i)) - p.velocity_max(i)) / p.velocity_max(i), 2);
      pen += std::pow(std::max(0.0, std::abs(w(b + model::kOmega + i)) - p.omega_max(i)) / p.omega_max(i), 2);
    }
  }
  return nlp.objective(w.data()) + 1e3 * pen;
}

/// Cold start: the excitation chosen by coordinate search on the merit (about 80 roll-outs, 3 ms):
/// force amplitude 0 to force_ball_n, flat or under the envelope, torque amplitude 0 to
/// tau_max / 2, period 1.2 to 4.8 s. With Gamma = 0 the search keeps no excitation.
Excitation searchExcitation(const PlannerNlp& nlp, const Eigen::VectorXd& w_shifted, double force_ball_n) {
  const double fm = force_ball_n, tm = nlp.problem().torque_max.minCoeff();
  Eigen::VectorXd w;
  Excitation best_ex;
  best_ex.period_s = 2.4;
  double best = rollOut(nlp, w_shifted, -1, best_ex, &w);
  auto tryExcitation = [&](const Excitation& ex) {
    const double v = rollOut(nlp, w_shifted, -1, ex, &w);
    if (v < best) {
      best = v;
      best_ex = ex;
    }
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (bool e : {false, true}) {
      for (double af : {0.0, 0.25, 0.5, 0.75, 1.0}) {
        Excitation ex = best_ex;
        ex.force_amp = af * fm;
        ex.envelope = e;
        tryExcitation(ex);
      }
    }
    for (double at : {0.0, 0.05, 0.1, 0.2, 0.35, 0.5}) {
      for (double per : {1.2, 1.8, 2.4, 3.6, 4.8}) {
        Excitation ex = best_ex;
        ex.torque_amp = at * tm;
        ex.period_s = per;
        tryExcitation(ex);
      }
    }
  }
  return best_ex;
}

/// The previous multipliers shifted like the primal blocks (bound multipliers 1e-6 and constraint
/// multipliers 0 where there is none); the Fisher total and its rows carry over as they are.
void shiftMultipliers(const PlannerNlp& nlp, const WarmStart& warm, int shift, bool tail_directions, PrimalDual* start) {
  const NlpProblem& p = nlp.problem();
  const int N = p.N;
  const int nobs = nlp.numObstacles();
  const int m = nlp.numConstraints();
  const Eigen::VectorXd& zl = warm.point.zl;
  const Eigen::VectorXd& zu = warm.point.zu;
  const Eigen::VectorXd& lambda = warm.point.lambda;
  start->zl = Eigen::VectorXd::Constant(nlp.numVariables(), 1e-6);
  start->zu = Eigen::VectorXd::Constant(nlp.numVariables(), 1e-6);
  start->lambda = Eigen::VectorXd::Zero(m);
  constexpr int R = PlannerNlp::kRowsPerStage;
  const int RF = PlannerNlp::forceRowsPerStage(p.force_constraint);
  for (int k = 0; k + shift <= N; ++k) {
    start->zl.segment(nlp.blockIndex(k), kB) = zl.segment(nlp.blockIndex(k + shift), kB);
    start->zu.segment(nlp.blockIndex(k), kB) = zu.segment(nlp.blockIndex(k + shift), kB);
    if (k + shift < N) start->lambda.segment(R * k, R) = lambda.segment(R * (k + shift), R);
    if (k + shift < N && RF > 0 && lambda.size() == m) {
      start->lambda.segment(nlp.forceRow(k), RF) = lambda.segment(nlp.forceRow(k + shift), RF);
    }
    if (k >= 1) {
      for (int j = 0; j < nobs; ++j) {
        start->zl.segment<3>(nlp.normalIndex(k, j)) = zl.segment<3>(nlp.normalIndex(k + shift, j));
        start->zu.segment<3>(nlp.normalIndex(k, j)) = zu.segment<3>(nlp.normalIndex(k + shift, j));
        start->lambda.segment<2>(nlp.obstacleRow(k, j)) = lambda.segment<2>(nlp.obstacleRow(k + shift, j));
      }
    }
  }
  // The tail's separating directions repeat the last node's (initialGuess, where the separation at
  // the tail's position holds; else the outward normal), and so do their multipliers.
  for (int k = std::max(1, N - shift + 1); tail_directions && k <= N; ++k) {
    for (int j = 0; j < nobs; ++j) {
      start->zl.segment<3>(nlp.normalIndex(k, j)) = zl.segment<3>(nlp.normalIndex(N, j));
      start->zu.segment<3>(nlp.normalIndex(k, j)) = zu.segment<3>(nlp.normalIndex(N, j));
      start->lambda.segment<2>(nlp.obstacleRow(k, j)) = lambda.segment<2>(nlp.obstacleRow(N, j));
    }
  }
  start->zl.segment<kNf>(nlp.fisherIndex()) = zl.segment<kNf>(nlp.fisherIndex());
  start->zu.segment<kNf>(nlp.fisherIndex()) = zu.segment<kNf>(nlp.fisherIndex());
  start->lambda.segment<kNf>(nlp.fisherRow()) = lambda.segment<kNf>(nlp.fisherRow());
  // The world bounds' braking rows (node N's): the previous plan's end's.
  const int nb = nlp.numBoundBrakeRows();
  if (nb > 0 && lambda.size() == m) {
    start->lambda.segment(nlp.boundBrakeRow(), nb) = lambda.segment(nlp.boundBrakeRow(), nb);
  }
  start->has_multipliers = true;
}

}  // namespace

int warmShift(const WarmStart* warm, double t0_s, const NlpProblem& p) {
  if (warm == nullptr || warm->num_obstacles != static_cast<int>(p.obstacles.size()) ||
      warm->point.zl.size() != warm->point.w.size()) {
    return -1;
  }
  const int shift = static_cast<int>(std::lround((t0_s - warm->t0_s) / p.dt));
  if (shift < 0 || 2 * shift > p.N) return -1;
  if (warm->point.w.size() != PlannerNlp::numVariablesFor(p)) return -1;
  return shift;
}

PrimalDual initialGuess(const PlannerNlp& nlp, const WarmStart* warm, int shift, double force_ball_n,
                        const std::vector<model::Ellipsoid>& obstacles, bool shift_directions) {
  PrimalDual start;
  const Eigen::VectorXd w_shifted = shiftedBlocks(nlp, warm, shift);
  if (shift < 0) {
    rollOut(nlp, w_shifted, shift, searchExcitation(nlp, w_shifted, force_ball_n), &start.w);
  } else {
    rollOut(nlp, w_shifted, shift, Excitation(), &start.w);
  }
  // Separating directions: warm, the previous solution's shifted like the blocks (the tail repeats
  // the last node's) wherever it still separates the rolled-out position with the clearance; else
  // (and cold) the outward unit normal at the guess's position. A warm start from fresh unit
  // normals everywhere puts every |n|^2 <= 1 row on its bound while the shifted multipliers say it
  // was inactive (far obstacles keep |n| < 1): measured on the bench's warm chains, the first steps
  // were then cut to 0.07-0.25 by the fraction to the boundary at those rows' slacks. A shifted
  // direction that no longer separates is not kept: measured in a mission replanning every 3 s, a
  // warm start infeasible at one separation row (2e-3) ended without a feasible iterate.
  const NlpProblem& p = nlp.problem();
  const int N = p.N;
  for (int k = 1; k <= N; ++k) {
    const Vec3 pk = start.w.segment<3>(nlp.blockIndex(k) + model::kPos);
    const Vec3 vk = start.w.segment<3>(nlp.blockIndex(k) + model::kVel);
    const double rho = p.clearanceAt(k);
    for (int j = 0; j < nlp.numObstacles(); ++j) {
      Vec3 n = outwardNormal(obstacles[static_cast<size_t>(j)], pk);
      if (shift >= 0 && shift_directions) {
        // Scaled back into the unit ball: a direction on its |n| = 1 bound carries the solver's
        // tolerance on either side of it.
        Vec3 ns = warm->point.w.segment<3>(nlp.normalIndex(std::min(k + shift, N), j));
        ns /= std::max(1.0, ns.norm());
        if (nlp.separationRow(k, j, ns, pk, vk) >= rho) n = ns;
      }
      start.w.segment<3>(nlp.normalIndex(k, j)) = n;
    }
  }
  if (shift >= 0) shiftMultipliers(nlp, *warm, shift, shift_directions, &start);
  return start;
}

}  // namespace local_planner
}  // namespace rattle
