#pragma once
/// \file
/// The rigid-body rates of paper eq. (3), written once as templates on raw arrays so that the same
/// code runs in double (rigid_body.h's dynamics(), the estimator's prediction) and in the local
/// planner's Dual numbers (exact first and second derivatives, stage_model.h).
///
/// x = [r_world, v_world, q_world_body (w first), omega_body] (13), u = [F_body, tau_body] (6):
/// \f[ \dot r = v,\quad \dot v = R(q)\,a,\quad \dot q = \tfrac12 q \otimes (0, \omega),\quad
///     \begin{bmatrix}a\\ \dot\omega\end{bmatrix} = M^{-1}
///     \begin{bmatrix} F - m\,\omega\times(\omega\times c) \\ \tau - \omega\times(J\omega)\end{bmatrix} \f]
/// with J = I_CM - m [c]x [c]x. With the centre of mass at CM0 (c = 0, as RATTLE assumes) this is
/// a = F / m and Euler's equations \f$ \dot\omega_i = (\tau_i - (I_k - I_j)\,\omega_j\omega_k) / I_i \f$
/// ((i, j, k) cyclic). R(q) is the quadratic form of q (exact for unit q).
#include "rattle/model/types.h"

namespace rattle {
namespace model {

/// R(q) v by the quadratic form (w^2 - |qv|^2) v + 2 (qv . v) qv + 2 w qv x v, q = [w, x, y, z].
template <typename T>
void rotateQuadratic(const T* q, const T* v, T* out) {
  const T s = q[0] * q[0] - (q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const T d = 2.0 * (q[1] * v[0] + q[2] * v[1] + q[3] * v[2]);
  const T tw = 2.0 * q[0];
  out[0] = s * v[0] + d * q[1] + tw * (q[2] * v[2] - q[3] * v[1]);
  out[1] = s * v[1] + d * q[2] + tw * (q[3] * v[0] - q[1] * v[2]);
  out[2] = s * v[2] + d * q[3] + tw * (q[1] * v[1] - q[2] * v[0]);
}

/// qdot = 0.5 q (x) (0, omega), q = [w, x, y, z], omega in body axes.
template <typename T>
void quaternionRates(const T* q, const T* w, T* qdot) {
  qdot[0] = -0.5 * (q[1] * w[0] + q[2] * w[1] + q[3] * w[2]);
  qdot[1] = 0.5 * (q[0] * w[0] + (q[2] * w[2] - q[3] * w[1]));
  qdot[2] = 0.5 * (q[0] * w[1] + (q[3] * w[0] - q[1] * w[2]));
  qdot[3] = 0.5 * (q[0] * w[2] + (q[1] * w[1] - q[2] * w[0]));
}

/// The constants of a centre of mass away from CM0 (row-major 3x3 J and 6x6 M^-1, see the file
/// comment); a null pointer in the rates below means c = 0.
struct CmOffsetTerms {
  double mass{0.0};
  double c[3]{0.0, 0.0, 0.0};
  double J[9]{};
  double Minv[36]{};
};

/// Body accelerations z = [a_body (3), omegadot_body (3)] at body rate w under u.
template <typename T>
void bodyAccelerations(const T* w, const T* u, double inv_mass, const double* inertia, const CmOffsetTerms* offset,
                       T* z) {
  if (offset == nullptr) {
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      const int k = (i + 2) % 3;
      z[i] = u[i] * inv_mass;
      z[3 + i] = (u[3 + i] - (inertia[k] - inertia[j]) * (w[j] * w[k])) * (1.0 / inertia[i]);
    }
    return;
  }
  const double* c = offset->c;
  const double* J = offset->J;
  // b = [F - m w x (w x c); tau - w x (J w)]
  const T wxc[3] = {w[1] * c[2] - w[2] * c[1], w[2] * c[0] - w[0] * c[2], w[0] * c[1] - w[1] * c[0]};
  T Jw[3];
  for (int i = 0; i < 3; ++i) Jw[i] = J[3 * i] * w[0] + J[3 * i + 1] * w[1] + J[3 * i + 2] * w[2];
  T b[6];
  b[0] = u[0] - offset->mass * (w[1] * wxc[2] - w[2] * wxc[1]);
  b[1] = u[1] - offset->mass * (w[2] * wxc[0] - w[0] * wxc[2]);
  b[2] = u[2] - offset->mass * (w[0] * wxc[1] - w[1] * wxc[0]);
  b[3] = u[3] - (w[1] * Jw[2] - w[2] * Jw[1]);
  b[4] = u[4] - (w[2] * Jw[0] - w[0] * Jw[2]);
  b[5] = u[5] - (w[0] * Jw[1] - w[1] * Jw[0]);
  for (int i = 0; i < 6; ++i) {
    T acc = offset->Minv[6 * i] * b[0];
    for (int j = 1; j < 6; ++j) acc += offset->Minv[6 * i + j] * b[j];
    z[i] = acc;
  }
}

/// Continuous 13-state rates f = xdot (the file comment's equations); inertia = [Ixx, Iyy, Izz]
/// about the CM; z_body, when not null, receives [a_body, omegadot_body].
template <typename T>
void rigidBodyRates(const T* x, const T* u, double inv_mass, const double* inertia, T* f,
                    const CmOffsetTerms* offset = nullptr, T* z_body = nullptr) {
  T z[6];
  bodyAccelerations(x + kOmega, u, inv_mass, inertia, offset, z);
  for (int i = 0; i < 3; ++i) f[kPos + i] = x[kVel + i];
  rotateQuadratic(x + kQuat, z, f + kVel);
  quaternionRates(x + kQuat, x + kOmega, f + kQuat);
  for (int i = 0; i < 3; ++i) f[kOmega + i] = z[3 + i];
  if (z_body != nullptr) {
    for (int i = 0; i < 6; ++i) z_body[i] = z[i];
  }
}

}  // namespace model
}  // namespace rattle
