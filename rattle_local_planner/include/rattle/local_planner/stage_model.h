#pragma once
/// \file
/// The discrete stage maps of the planner, written once as templates so that they can be
/// evaluated in double (values) and in Dual (exact first and second derivatives).
///
/// With the centre of mass at CM0 (c = 0, as RATTLE assumes):
/// \f[ \dot r = v,\quad \dot v = R(q) F / m,\quad \dot q = \tfrac12 q \otimes (0, \omega),\quad
///     \dot\omega_i = (\tau_i - (I_k - I_j)\,\omega_j \omega_k) / I_i \f]
/// ((i, j, k) cyclic): the model's rates (rattle/model/rigid_body_rates.h, the one rate function of
/// rigid_body.h's dynamics) and the model's RK4 step (rattle/model/rk4.h), so rk4Rigid equals
/// model::rk4Step.
///
/// Sensitivities to I = [Ixx, Iyy, Izz] (3x3, row-major, S(r, c) = S[3 r + c]). Euler's equations
/// depend on omega, tau and I only, so the omega block of rk4Step is the RK4 step of the omega
/// subsystem alone, and the exact derivative of that step with respect to I is the RK4 step of the
/// variational system
/// \f[ \dot S_\omega = \frac{\partial \dot\omega}{\partial \omega} S_\omega + \frac{\partial \dot\omega}{\partial I},
///     \qquad \dot S_\phi = S_\omega - [\omega]_\times S_\phi \f]
/// (S_phi: body-frame attitude error) taken together with omega (RK4 commutes with
/// differentiation). rk4AttitudeInformation implements it with the filter-gain terms of
/// information.h added (zero gains: the plain sensitivities).
#include "rattle/model/rigid_body_rates.h"
#include "rattle/model/rk4.h"

namespace rattle {
namespace local_planner {

using model::rigidBodyRates;

/// World force R(q) F of a body force F at attitude q (w first), with the quadratic form of the
/// rates (model::rotateQuadratic): the world force the plan row carries to the tube MPC (exact for
/// unit q, |q|^2 R(q/|q|) F otherwise, as in the dynamics).
template <typename T>
void worldForce(const T* q, const T* f, T* out) {
  model::rotateQuadratic(q, f, out);
}

/// Hessian of L^T worldForce(q, F) with respect to (q, F) (q = [w, qv] w first, then F; 7 x 7) in
/// closed form: L^T R F = s (L.F) + 2 (qv.F)(qv.L) + 2 w qv.(F x L) with s = w^2 - |qv|^2 is
/// quadratic in q and linear in F, so its (F, F) block is zero.
inline Eigen::Matrix<double, 7, 7> worldForceHessian(const double* q, const double* f, const double* l) {
  using V3 = Eigen::Vector3d;
  const double w = q[0];
  const V3 qv(q[1], q[2], q[3]), F(f[0], f[1], f[2]), L(l[0], l[1], l[2]);
  const double lf = L.dot(F);
  Eigen::Matrix<double, 7, 7> H = Eigen::Matrix<double, 7, 7>::Zero();
  H(0, 0) = 2.0 * lf;
  H.block<3, 1>(1, 0) = 2.0 * F.cross(L);
  H.block<3, 3>(1, 1) = 2.0 * (F * L.transpose() + L * F.transpose());
  H.block<3, 3>(1, 1).diagonal().array() -= 2.0 * lf;
  // d/dF of L^T R F = s L + 2 (qv.L) qv + 2 w (L x qv), differentiated in w and qv.
  H.block<3, 1>(4, 0) = 2.0 * (w * L + L.cross(qv));
  Eigen::Matrix3d Fq = 2.0 * (qv * L.transpose() - L * qv.transpose());
  Fq.diagonal().array() += 2.0 * qv.dot(L);
  Fq += 2.0 * w * model::skew(L);
  H.block<3, 3>(4, 1) = Fq;
  H.block<1, 3>(0, 1) = H.block<3, 1>(1, 0).transpose();
  H.block<1, 3>(0, 4) = H.block<3, 1>(4, 0).transpose();
  H.block<3, 3>(1, 4) = Fq.transpose();
  return H;
}

/// One RK4 step (model::rk4Step) of the rates with u held over h.
template <typename T>
void rk4Rigid(const T* x, const T* u, double inv_mass, const double* inertia, double h, T* out) {
  model::rk4Step<model::kNx>(x, h, [&](int, const T* y, T* k) { rigidBodyRates(y, u, inv_mass, inertia, k); }, out);
}

/// Vector-Jacobian product of rigidBodyRates: xbar += mu^T df/dx, ubar += mu^T df/du
/// (the reverse-mode derivative, written by hand from the rates above). mu is of type T or double
/// (a constant: model::rk4StepVjp's last stage).
template <typename T, typename M>
void rigidBodyRatesVjp(const T* x, const T* u, double inv_mass, const double* inertia, const M* mu, T* xbar,
                       T* ubar) {
  const T& qw = x[6];
  const T qv[3] = {x[7], x[8], x[9]};
  const T a[3] = {u[0] * inv_mass, u[1] * inv_mass, u[2] * inv_mass};
  const M* mv = mu + 3;
  // r rows: f_r = v.
  for (int i = 0; i < 3; ++i) xbar[3 + i] += mu[i];
  // v rows: mu_v . R(q) a = (w^2 - |qv|^2)(mu.a) + 2 (qv.a)(qv.mu) + 2 w mu.(qv x a)
  const T ma = mv[0] * a[0] + mv[1] * a[1] + mv[2] * a[2];
  const T qa = qv[0] * a[0] + qv[1] * a[1] + qv[2] * a[2];
  const T qm = qv[0] * mv[0] + qv[1] * mv[1] + qv[2] * mv[2];
  const T s = qw * qw - (qv[0] * qv[0] + qv[1] * qv[1] + qv[2] * qv[2]);
  const T qxa[3] = {qv[1] * a[2] - qv[2] * a[1], qv[2] * a[0] - qv[0] * a[2], qv[0] * a[1] - qv[1] * a[0]};
  const T axm[3] = {a[1] * mv[2] - a[2] * mv[1], a[2] * mv[0] - a[0] * mv[2], a[0] * mv[1] - a[1] * mv[0]};
  const T mxq[3] = {mv[1] * qv[2] - mv[2] * qv[1], mv[2] * qv[0] - mv[0] * qv[2], mv[0] * qv[1] - mv[1] * qv[0]};
  xbar[6] += 2.0 * (qw * ma + (mv[0] * qxa[0] + mv[1] * qxa[1] + mv[2] * qxa[2]));
  for (int i = 0; i < 3; ++i) {
    xbar[7 + i] += 2.0 * (a[i] * qm + mv[i] * qa + qw * axm[i] - qv[i] * ma);
    ubar[i] += (s * mv[i] + 2.0 * (qm * qv[i] + qw * mxq[i])) * inv_mass;
  }
  // q rows: 0.5 (-mu_w (qv.w) + mu_qv.(qw w + qv x w))
  const T* w = x + 10;
  const M& mw = mu[6];
  const M* mq = mu + 7;
  const T wxm[3] = {w[1] * mq[2] - w[2] * mq[1], w[2] * mq[0] - w[0] * mq[2], w[0] * mq[1] - w[1] * mq[0]};
  const T mqxq[3] = {mq[1] * qv[2] - mq[2] * qv[1], mq[2] * qv[0] - mq[0] * qv[2], mq[0] * qv[1] - mq[1] * qv[0]};
  xbar[6] += 0.5 * (mq[0] * w[0] + mq[1] * w[1] + mq[2] * w[2]);
  for (int i = 0; i < 3; ++i) {
    xbar[7 + i] += 0.5 * (wxm[i] - mw * w[i]);
    xbar[10 + i] += 0.5 * (qw * mq[i] + mqxq[i] - mw * qv[i]);
  }
  // omega rows: Euler's equations.
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const int k = (i + 2) % 3;
    const double inv = 1.0 / inertia[i];
    const double cij = -(inertia[k] - inertia[j]) * inv;
    const M& m = mu[10 + i];
    ubar[3 + i] += m * inv;
    xbar[10 + j] += m * (x[10 + k] * cij);
    xbar[10 + k] += m * (x[10 + j] * cij);
  }
}

/// The stage points of rk4Rigid (model::rk4StagePoints), the forward half of rk4RigidVjp.
template <typename T>
void rk4RigidStagePoints(const T* x, const T* u, double inv_mass, const double* inertia, double h,
                         T (&y)[4][model::kNx], T (&k)[3][model::kNx]) {
  model::rk4StagePoints<model::kNx>(x, h, [&](int, const T* ys, T* ks) { rigidBodyRates(ys, u, inv_mass, inertia, ks); },
                                    y, k);
}

/// The end of rk4Rigid from its stage points (rk4RigidStagePoints at x, u): out = rk4Rigid(x, u).
template <typename T>
void rk4RigidFromStagePoints(const T* x, const T* u, double inv_mass, const double* inertia, double h,
                             const T (&y)[4][model::kNx], const T (&k)[3][model::kNx], T* out) {
  model::rk4StepFromStagePoints<model::kNx>(
      x, h, [&](int, const T* ys, T* ks) { rigidBodyRates(ys, u, inv_mass, inertia, ks); }, y, k, out);
}

/// rk4RigidVjp from the step's stage points y (rk4RigidStagePoints at x, u).
template <typename T>
void rk4RigidVjpAt(const T (&y)[4][model::kNx], const T* u, double inv_mass, const double* inertia, double h,
                   const double* lambda, T* xbar, T* ubar) {
  for (int i = 0; i < 6; ++i) ubar[i] = T(0.0);
  model::rk4StepVjp<model::kNx>(
      y, h, lambda,
      [&](int, const T* ys, const auto* mu, T* ybar) { rigidBodyRatesVjp(ys, u, inv_mass, inertia, mu, ybar, ubar); },
      xbar);
}

/// Gradient of lambda^T rk4Rigid(x, u) with respect to x and u (reverse mode through the stages).
template <typename T>
void rk4RigidVjp(const T* x, const T* u, double inv_mass, const double* inertia, double h, const double* lambda,
                 T* xbar, T* ubar) {
  T y[4][model::kNx], k[3][model::kNx];
  rk4RigidStagePoints(x, u, inv_mass, inertia, h, y, k);
  rk4RigidVjpAt(y, u, inv_mass, inertia, h, lambda, xbar, ubar);
}

/// Rates of the omega subsystem and of the filtered inertia sensitivities of the attitude channels;
/// z = [omega (3), S_w (9), S_phi (9)] (S(r, c) = S[3 r + c], row r = body axis, column c = I_c).
/// With gains K (per body axis i, gain[4 i .. 4 i + 3] = K_pp, K_pw, K_wp, K_ww, 1/s) of the
/// theta-known motion filter (information.h):
/// \f[ \dot S_\omega = \frac{\partial\dot\omega}{\partial\omega} S_\omega + \frac{\partial\dot\omega}{\partial I}
///       - K_{\omega\phi} S_\phi - K_{\omega\omega} S_\omega,\qquad
///     \dot S_\phi = S_\omega - [\omega]_\times S_\phi - K_{\phi\phi} S_\phi - K_{\phi\omega} S_\omega \f]
/// (gains act per body axis, i.e. per row). With K = 0 these are the plain sensitivities
/// d omega / dI and d phi / dI of the body-frame attitude error (q = qhat Exp(phi)).
constexpr int kNz = 21;
template <typename T>
void attitudeInformationRates(const T* z, const T* tau, const double* inertia, const double* gain, T* zd) {
  const T* w = z;
  const T* S = z + 3;
  const T* P = z + 12;
  T wdot[3];
  T A[3][3];
  T G[3][3];
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const int k = (i + 2) % 3;
    const double inv = 1.0 / inertia[i];
    const T wjk = w[j] * w[k];
    wdot[i] = (tau[i] - (inertia[k] - inertia[j]) * wjk) * inv;
    A[i][i] = T(0.0);
    A[i][j] = w[k] * (-(inertia[k] - inertia[j]) * inv);
    A[i][k] = w[j] * (-(inertia[k] - inertia[j]) * inv);
    G[i][i] = wdot[i] * (-inv);
    G[i][j] = wjk * inv;
    G[i][k] = wjk * (-inv);
  }
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const int k = (i + 2) % 3;
    const double kpp = gain[4 * i], kpw = gain[4 * i + 1], kwp = gain[4 * i + 2], kww = gain[4 * i + 3];
    zd[i] = wdot[i];
    for (int c = 0; c < 3; ++c) {
      T acc = G[i][c];
      for (int l = 0; l < 3; ++l) {
        if (l != i) acc += A[i][l] * S[3 * l + c];
      }
      zd[3 + 3 * i + c] = acc - kwp * P[3 * i + c] - kww * S[3 * i + c];
      // -(omega x s)_i = -w_j s_k + w_k s_j
      zd[12 + 3 * i + c] = (1.0 - kpw) * S[3 * i + c] - w[j] * P[3 * k + c] + w[k] * P[3 * j + c] - kpp * P[3 * i + c];
    }
  }
}

/// Vector-Jacobian product of attitudeInformationRates: zbar += mu^T dzd/dz, taubar += mu^T dzd/dtau
/// (reverse mode, written by hand from the rates above). mu is of type T or double (a constant).
template <typename T, typename M>
void attitudeInformationRatesVjp(const T* z, const T* tau, const double* inertia, const double* gain, const M* mu,
                                 T* zbar, T* taubar) {
  (void)tau;
  const T* w = z;
  const T* S = z + 3;
  const T* P = z + 12;
  const M* mS = mu + 3;
  const M* mP = mu + 12;
  T* wbar = zbar;
  T* Sbar = zbar + 3;
  T* Pbar = zbar + 12;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const int k = (i + 2) % 3;
    const double inv = 1.0 / inertia[i];
    const double ci = -(inertia[k] - inertia[j]) * inv;
    const double kpp = gain[4 * i], kpw = gain[4 * i + 1], kwp = gain[4 * i + 2], kww = gain[4 * i + 3];
    // S_w rows: G(i, c) + A(i, j) S(j, c) + A(i, k) S(k, c) - K_wp P(i, c) - K_ww S(i, c),
    // A(i, j) = w_k ci, A(i, k) = w_j ci.
    T sj = T(0.0), sk = T(0.0);
    for (int c = 0; c < 3; ++c) {
      Sbar[3 * j + c] += mS[3 * i + c] * (w[k] * ci);
      Sbar[3 * k + c] += mS[3 * i + c] * (w[j] * ci);
      Sbar[3 * i + c] += mS[3 * i + c] * (-kww);
      Pbar[3 * i + c] += mS[3 * i + c] * (-kwp);
      sj += mS[3 * i + c] * S[3 * j + c];
      sk += mS[3 * i + c] * S[3 * k + c];
    }
    wbar[k] += sj * ci;
    wbar[j] += sk * ci;
    // G(i, i) = -wdot_i inv, G(i, j) = w_j w_k inv, G(i, k) = -w_j w_k inv; zd(i) = wdot_i.
    const T wdotbar = mu[i] - mS[3 * i + i] * inv;
    const T wjkbar = (mS[3 * i + j] - mS[3 * i + k]) * inv + wdotbar * ci;
    taubar[i] += wdotbar * inv;
    wbar[j] += wjkbar * w[k];
    wbar[k] += wjkbar * w[j];
    // S_phi rows: (1 - K_pw) S(i, c) - w_j P(k, c) + w_k P(j, c) - K_pp P(i, c).
    T pk = T(0.0), pj = T(0.0);
    for (int c = 0; c < 3; ++c) {
      const M& m = mP[3 * i + c];
      Sbar[3 * i + c] += m * (1.0 - kpw);
      Pbar[3 * k + c] -= m * w[j];
      Pbar[3 * j + c] += m * w[k];
      Pbar[3 * i + c] += m * (-kpp);
      pk += m * P[3 * k + c];
      pj += m * P[3 * j + c];
    }
    wbar[j] -= pk;
    wbar[k] += pj;
  }
}

/// The stage points of rk4AttitudeInformation (model::rk4StagePoints), the forward half of
/// rk4AttitudeInformationVjp.
template <typename T>
void rk4AttitudeInformationStagePoints(const T* z, const T* tau, const double* inertia, const double* gain, double h,
                                       T (&y)[4][kNz], T (&k)[3][kNz]) {
  model::rk4StagePoints<kNz>(
      z, h, [&](int, const T* ys, T* ks) { attitudeInformationRates(ys, tau, inertia, gain, ks); }, y, k);
}

/// The end of rk4AttitudeInformation from its stage points (rk4AttitudeInformationStagePoints at
/// z, tau): out = rk4AttitudeInformation(z, tau).
template <typename T>
void rk4AttitudeInformationFromStagePoints(const T* z, const T* tau, const double* inertia, const double* gain,
                                           double h, const T (&y)[4][kNz], const T (&k)[3][kNz], T* out) {
  model::rk4StepFromStagePoints<kNz>(
      z, h, [&](int, const T* ys, T* ks) { attitudeInformationRates(ys, tau, inertia, gain, ks); }, y, k, out);
}

/// rk4AttitudeInformationVjp from the step's stage points y (rk4AttitudeInformationStagePoints at z, tau).
template <typename T>
void rk4AttitudeInformationVjpAt(const T (&y)[4][kNz], const T* tau, const double* inertia, const double* gain,
                                 double h, const double* lambda, T* zbar, T* taubar) {
  for (int i = 0; i < 3; ++i) taubar[i] = T(0.0);
  model::rk4StepVjp<kNz>(
      y, h, lambda,
      [&](int, const T* ys, const auto* mu, T* ybar) {
        attitudeInformationRatesVjp(ys, tau, inertia, gain, mu, ybar, taubar);
      },
      zbar);
}

/// Gradient of lambda^T rk4AttitudeInformation(z, tau) with respect to z and tau (reverse mode
/// through the stages). With T a first-order Dual seeded on (omega, tau), the gradients'
/// derivatives are the second derivatives of lambda^T Psi: the (omega, tau) block and, in
/// zbar[3..], the mixed ((S_w, S_phi), (omega, tau)) block (Psi is affine in S_w, S_phi).
template <typename T>
void rk4AttitudeInformationVjp(const T* z, const T* tau, const double* inertia, const double* gain, double h,
                               const double* lambda, T* zbar, T* taubar) {
  T y[4][kNz], k[3][kNz];
  rk4AttitudeInformationStagePoints(z, tau, inertia, gain, h, y, k);
  rk4AttitudeInformationVjpAt(y, tau, inertia, gain, h, lambda, zbar, taubar);
}

/// One RK4 step of attitudeInformationRates with tau and the gains held over h;
/// z = [omega (3), S_w (9), S_phi (9)].
template <typename T>
void rk4AttitudeInformation(const T* z, const T* tau, const double* inertia, const double* gain, double h, T* out) {
  model::rk4Step<kNz>(z, h, [&](int, const T* y, T* k) { attitudeInformationRates(y, tau, inertia, gain, k); }, out);
}

}  // namespace local_planner
}  // namespace rattle
