#include "rattle/tube_mpc/attitude_control.h"

#include <cmath>

#include "rattle/tube_mpc/settings.h"

namespace rattle {
namespace tube_mpc {

using model::Vec3;

AttitudeControlGains attitudeGains(const TubeMpcSettings& s) {
  AttitudeControlGains g;
  g.natural_frequency_radps = s.attitude_natural_frequency_radps;
  g.damping_ratio = s.attitude_damping_ratio;
  g.torque_norm_max_Nm = s.torque_norm_max_Nm;
  return g;
}

Vec3 attitudeError(const Eigen::Quaterniond& q, const Eigen::Quaterniond& q_ref) {
  const Eigen::Quaterniond qe = q_ref.normalized().conjugate() * q.normalized();
  const double sgn = qe.w() < 0.0 ? -1.0 : 1.0;
  return 2.0 * sgn * qe.vec();
}

AttitudeCommand attitudeControl(const AttitudeControlGains& g, const Eigen::Quaterniond& q_world_body,
                                const Vec3& omega_body, const AttitudeReference& ref, const Vec3& inertia_diag_hat,
                                const Vec3& torque_max_body) {
  // q_e: body -> planned body; its conjugate takes planned-body vectors into body axes.
  const Eigen::Quaterniond q_ref_body = ref.q_world_body.normalized().conjugate() * q_world_body.normalized();
  const double sgn = q_ref_body.w() < 0.0 ? -1.0 : 1.0;
  const Vec3 e = 2.0 * sgn * q_ref_body.vec();
  const Eigen::Quaterniond q_body_ref = q_ref_body.conjugate();
  const Vec3 omega_ref_in_body = q_body_ref * ref.omega_body;
  const Vec3 omega_err = omega_body - omega_ref_in_body;

  const Vec3& J = inertia_diag_hat;
  // The plan's angular acceleration under the current model (planned body axes).
  const Vec3 alpha_ref = (ref.tau_body - ref.omega_body.cross(J.cwiseProduct(ref.omega_body))).cwiseQuotient(J);
  const double wn = g.natural_frequency_radps;
  const Vec3 alpha_body = q_body_ref * alpha_ref - omega_body.cross(omega_ref_in_body) - wn * wn * e -
                          2.0 * g.damping_ratio * wn * omega_err;

  AttitudeCommand out;
  out.tau_body = J.cwiseProduct(alpha_body) + omega_body.cross(J.cwiseProduct(omega_body));
  // A torque at a limit to rounding (e.g. a planned torque on the box, through J_hat and back) is
  // not reported as saturated.
  constexpr double kRel = 1e-9;
  const double n = out.tau_body.norm();
  if (n > g.torque_norm_max_Nm) {
    out.tau_body *= g.torque_norm_max_Nm / n;
    out.saturated = n > g.torque_norm_max_Nm * (1.0 + kRel);
  }
  for (int i = 0; i < 3; ++i) {
    const double lim = torque_max_body(i), v = out.tau_body(i);
    if (std::abs(v) > lim) {
      out.tau_body(i) = v > 0.0 ? lim : -lim;
      out.saturated = out.saturated || std::abs(v) > lim * (1.0 + kRel);
    }
  }
  return out;
}

}  // namespace tube_mpc
}  // namespace rattle
