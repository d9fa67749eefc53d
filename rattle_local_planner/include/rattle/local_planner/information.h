#pragma once
/// \file
/// Fisher information of theta = [m, Ixx, Iyy, Izz] over a plan and the information cost.
///
/// MEASUREMENT MODEL. The channels, noise levels, rate and process noise are the estimator's
/// (model::MeasurementModel, produced by EstimatorSettings::measurementModel()): odometry attitude
/// (sigma_phi) and v_world (sigma_v), omega_body from the IMU and/or odometry (sigma_w, each used
/// channel counted), IMU acceleration a = F_body / m (sigma_a), all at rate f; white body force and
/// torque process noise with PSDs q_F, q_tau.
///
/// DERIVATION. The estimator is an augmented-state EKF: the motion states x (v, attitude, omega)
/// are unknown too and are driven by the process noise, so the information on theta is not the
/// sum of squared sensitivities of the measurements (that would treat the motion as known up to
/// theta). For a linear(ised) Gaussian state-space model the log-likelihood of theta is the sum
/// over the innovations e_k = y_k - H xhat_k(theta) of the filter of the motion given theta
/// (prediction-error decomposition), hence
/// \f[ F = \sum_k \Big(\frac{\partial e_k}{\partial\theta}\Big)^\top R^{-1} \frac{\partial e_k}{\partial\theta},
///     \qquad \frac{\partial e_k}{\partial\theta} = -H\,\sigma_k,\qquad
///     \dot\sigma = (A - K H)\,\sigma + \frac{\partial f}{\partial\theta},\ \sigma(t_0) = 0 \f]
/// with sigma = d xhat / d theta (the filtered sensitivity) and K(t) the gain of the theta-known
/// motion filter (model::MeasurementModel::motionFilterGains: its covariance recursion from the
/// estimator's initialisation through the time it has tracked the motion, then along the plan).
/// With K = 0 sigma is the plain sensitivity d x / d theta; K > 0 makes sensitivity that the
/// motion states can absorb (process noise, an uncertain start state) leak away at the filter's
/// bandwidth: this is what keeps long-horizon sums from overstating the information. In continuous
/// time (f much faster than every bandwidth) the sum is f dt per plan step of |H sigma|^2_{R^-1}.
/// Channels, per plan step k (n_s = f dt samples) and node k (sigma at t_k; trapezoid weights
/// nu_k = 1 for 0 < k < N, 1/2 at k = N, sigma_0 = 0):
/// - acceleration (no motion state in h): de/dm = F_body / m^2, F_mm += n_s |F_k|^2 / (m^4 sigma_a^2);
/// - velocity: v' = R(q) F / m, so d v' / dm = -v' / m and sigma_v = -w / m with
///   w' = v' - K_v w: the velocity change the filter has not absorbed. Over a step with v' taken
///   constant: \f$ w_{k+1} = a_k w_k + b_k (v_{k+1} - v_k),\ a_k = e^{-K_v dt},\ b_k = (1 - a_k)/(K_v dt) \f$,
///   F_mm += nu_k n_s |w_k|^2 / (m^2 sigma_v^2);
/// - attitude and rate on the inertia (stage_model.h, attitudeInformationRates):
///   S_w = d omegahat / dI and S_phi = d phihat / dI (body axes) follow the filtered variational
///   system of Euler's equations and the attitude kinematics, integrated with the dynamics' RK4;
///   F_II += nu_k n_s (S_w^T S_w / sigma_w^2 (times the rate channels used) + S_phi^T S_phi / sigma_phi^2).
/// Neglected, with the reason: the velocity's dependence on I through R(q) (d v = int R [a]x dphi:
/// at most |a| T = 0.19 m/s per rad over a 12 s push at the force limit, against the attitude's
/// own 1 and sigma_v / sigma_phi = 2.2, so below 1 % of the attitude channel's information and
/// F_mI = 0); the
/// gyroscopic and frame-rotation couplings in the gains K (not in sigma) and the cross-covariance
/// of motion and theta at the plan start (the prior enters as P^-1 of theta alone).
/// F is stored as its 7 distinct entries [F_mm, F_xx, F_xy, F_xz, F_yy, F_yz, F_zz] (x, y, z = Ixx,
/// Iyy, Izz).
#include <array>
#include <vector>

#include "rattle/local_planner/settings.h"
#include "rattle/model/measurement.h"

namespace rattle {
namespace local_planner {

constexpr int kNf = 7;
using FisherVec = Eigen::Matrix<double, kNf, 1>;
using FisherHess = Eigen::Matrix<double, kNf, kNf>;
using model::Mat4;
using model::State;

/// Row and column in the 4x4 matrix of packed entry p.
inline void fisherEntry(int p, int* a, int* b) {
  static const int kA[kNf] = {0, 1, 1, 1, 2, 2, 3};
  static const int kB[kNf] = {0, 1, 2, 3, 2, 3, 3};
  *a = kA[p];
  *b = kB[p];
}
Mat4 unpackFisher(const FisherVec& f);
FisherVec packFisher(const Mat4& F);

/// Information states of one node: [S_w (9), S_phi (9), w (3)] (see above), in the planner's block order.
constexpr int kNinfo = 21;
using InfoState = Eigen::Matrix<double, kNinfo, 1>;

/// The measurement model reduced to one plan: weights per step and the filter gains per step.
struct FisherModel {
  int steps{0};
  double c_accel{0.0};  ///< n_s / (m^4 sigma_a^2), 1/(N^2 kg^2); 0 without the accelerometer
  double c_vel{0.0};    ///< n_s / (m^2 sigma_v^2), 1/((m/s)^2 kg^2)
  double c_omega{0.0};  ///< n_s sum over rate channels of 1 / sigma_w^2, 1/(rad/s)^2
  double c_att{0.0};    ///< n_s / sigma_phi^2, 1/rad^2
  std::vector<std::array<double, 12>> gain;  ///< per step: attitude/rate gains per body axis (1/s)
  std::vector<double> vel_decay;             ///< per step: a_k
  std::vector<double> vel_gain;              ///< per step: b_k
  /// Throws model::ConfigError (the model's origin) when the measurement model is invalid.
  static FisherModel make(const model::MeasurementModel& mm, const Theta& theta, double dt, int steps,
                          double motion_tracked_s);
  /// Trapezoid weight nu_k of node k = 1..N.
  double nodeWeight(int k) const { return k < steps ? 1.0 : 0.5; }
};

/// Information states of node k + 1 from node k (the same maps as the planner's constraints).
InfoState informationStep(const FisherModel& fm, int k, const State& xk, const State& xk1, const model::Input& uk,
                          const Theta& theta, double dt, const InfoState& ik);

/// Fisher information of a plan: x has N+1 states, u N inputs, theta the model used.
Mat4 planFisher(const std::vector<model::State>& x, const std::vector<model::Input>& u, const Theta& theta,
                double dt, const FisherModel& fm);

/// The information term phi(F) = Gamma^T diag((B + F)^-1) with B = P^-1 (prior-aware) or
/// diag(regularisation) (plain), and its exact gradient and Hessian in the packed entries:
/// \f[ \partial\phi/\partial F_p = -\mathrm{tr}(W E_p),\quad
///     \partial^2\phi/\partial F_p\partial F_q = 2\,\mathrm{tr}(W E_p M^{-1} E_q),\quad
///     M = B + F,\ W = M^{-1}\mathrm{diag}(\Gamma) M^{-1} \f]
/// with E_p the symmetric unit matrix of entry p.
struct InformationCost {
  Mat4 base{Mat4::Zero()};
  Theta gamma{Theta::Zero()};
  static InformationCost make(const LocalPlannerSettings& s, const Mat4& covariance, const Theta& gamma);
  /// Returns phi; gradient / Hessian when non-null. Returns +inf when B + F is not positive definite.
  double evaluate(const FisherVec& f, FisherVec* grad, FisherHess* hess) const;
  /// (B + F)^-1 diagonal: predicted variances (prior-aware) or the plain term per parameter.
  Theta termDiagonal(const FisherVec& f) const;
};

}  // namespace local_planner
}  // namespace rattle
