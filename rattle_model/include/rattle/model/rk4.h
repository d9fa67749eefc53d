#pragma once
/// \file
/// The classical fourth-order Runge-Kutta step, written once for every integrator of the project
/// (rigid_body.h's rk4Step, the estimator's prediction, the local planner's stage maps in double
/// and in Dual numbers), with the derivative sweeps the callers need:
/// \f[ y_1 = x,\ y_2 = x + \tfrac h2 k_1,\ y_3 = x + \tfrac h2 k_2,\ y_4 = x + h k_3,\quad k_s = f(y_s),\qquad
///     x^+ = x + \tfrac h6 (k_1 + 2 k_2 + 2 k_3 + k_4). \f]
/// `rates(s, y, k)` evaluates k = f(y) at stage s = 0..3 (the stage index lets a caller keep each
/// stage's Jacobians); inputs are held over the step (zero-order hold).

namespace rattle {
namespace model {

/// The four stage points y_1..y_4 of the step (and k_1..k_3 on the way).
template <int N, typename T, typename Rates>
void rk4StagePoints(const T* x, double h, Rates&& rates, T (&y)[4][N], T (&k)[3][N]) {
  const double step[3] = {0.5 * h, 0.5 * h, h};
  for (int i = 0; i < N; ++i) y[0][i] = x[i];
  for (int s = 0; s < 3; ++s) {
    rates(s, static_cast<const T*>(y[s]), k[s]);
    for (int i = 0; i < N; ++i) y[s + 1][i] = x[i] + step[s] * k[s][i];
  }
}

/// The end of a step from its stage points and k_1..k_3 (rk4StagePoints): out = x+, evaluating k_4
/// here (out may not alias x).
template <int N, typename T, typename Rates>
void rk4StepFromStagePoints(const T* x, double h, Rates&& rates, const T (&y)[4][N], const T (&k)[3][N], T* out) {
  T k4[N];
  rates(3, static_cast<const T*>(y[3]), k4);
  for (int i = 0; i < N; ++i) out[i] = x[i] + (h / 6.0) * (k[0][i] + 2.0 * (k[1][i] + k[2][i]) + k4[i]);
}

/// One RK4 step of length h: out = x+ (out may not alias x).
template <int N, typename T, typename Rates>
void rk4Step(const T* x, double h, Rates&& rates, T* out) {
  T y[4][N], k[3][N];
  rk4StagePoints<N>(x, h, rates, y, k);
  rk4StepFromStagePoints<N>(x, h, rates, y, k, out);
}

/// Reverse sweep of one step: xbar = lambda^T dx+/dx, with y the stage points (rk4StagePoints).
/// `rates_vjp(s, y_s, mu, ybar)` adds mu^T df/dy at y_s to ybar (and may accumulate the
/// derivatives of held inputs itself). At the last stage mu = lambda h / 6 does not depend on x:
/// it comes as a `const double*` there (cheaper products when T carries derivatives), as a
/// `const T*` at the other stages, so rates_vjp takes either.
template <int N, typename T, typename RatesVjp>
void rk4StepVjp(const T (&y)[4][N], double h, const double* lambda, RatesVjp&& rates_vjp, T* xbar) {
  const double divisor[3] = {6.0, 3.0, 3.0};  // x+ = x + h (k_1 / 6 + k_2 / 3 + k_3 / 3 + k_4 / 6)
  const double step[3] = {0.5 * h, 0.5 * h, h};  // y_{s+1} = x + step[s] k_s
  T kb[3][N], yb[N];
  double kb4[N];
  for (int i = 0; i < N; ++i) {
    xbar[i] = T(lambda[i]);
    for (int s = 0; s < 3; ++s) kb[s][i] = T(lambda[i] * h / divisor[s]);
    kb4[i] = lambda[i] * h / 6.0;
  }
  for (int s = 3; s >= 0; --s) {
    for (int i = 0; i < N; ++i) yb[i] = T(0.0);
    if (s == 3) {
      rates_vjp(s, static_cast<const T*>(y[s]), static_cast<const double*>(kb4), yb);
    } else {
      rates_vjp(s, static_cast<const T*>(y[s]), static_cast<const T*>(kb[s]), yb);
    }
    for (int i = 0; i < N; ++i) {
      xbar[i] += yb[i];
      if (s > 0) kb[s - 1][i] += step[s - 1] * yb[i];
    }
  }
}

/// Forward sensitivity of one step to a parameter p of the rates, from the stage Jacobians
/// A_s = df/dy (at y_s) and the direct derivatives D_s = df/dp (at y_s), with dx/dp = 0:
/// dk_1 = D_1, dk_s = A_s (c_s h dk_{s-1}) + D_s (c = 1/2, 1/2, 1), result (h/6)(dk_1 + 2 dk_2 + 2 dk_3 + dk_4).
/// For dx+/dx take D_s = A_s and add the identity. `restrict(d)` maps a sensitivity to the rows
/// A_s multiplies (the identity for the full state; a block when A_s keeps only the columns that
/// act, as the estimator's).
template <typename StageJac, typename Sens, typename Restrict>
Sens rk4Sensitivity(const StageJac (&A)[4], const Sens (&D)[4], double h, Restrict&& restrict) {
  const double step[3] = {0.5 * h, 0.5 * h, h};
  Sens dk[4];
  dk[0] = D[0];
  for (int s = 1; s < 4; ++s) {
    dk[s] = D[s];
    dk[s].noalias() += A[s] * (step[s - 1] * restrict(dk[s - 1]));
  }
  return (h / 6.0) * (dk[0] + 2.0 * dk[1] + 2.0 * dk[2] + dk[3]);
}

/// rk4Sensitivity for stage Jacobians over the whole state.
template <typename StageJac, typename Sens>
Sens rk4Sensitivity(const StageJac (&A)[4], const Sens (&D)[4], double h) {
  return rk4Sensitivity(A, D, h, [](const Sens& d) -> const Sens& { return d; });
}

}  // namespace model
}  // namespace rattle
