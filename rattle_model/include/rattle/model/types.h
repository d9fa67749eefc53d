#pragma once
/// \file
/// Fixed-size types and the state/input layout shared by every RATTLE component.
///
/// Conventions (used everywhere in the project):
/// - SI units: m, m/s, rad, rad/s, kg, kg m^2, N, N m, s.
/// - Frames: `world` is inertial; `body` is fixed to the robot at the reference point CM0.
/// - State x (13): [r_world(3), v_world(3), q_world_body(4), omega_body(3)]
///   where q_world_body is stored **w-first** [qw, qx, qy, qz] (Eigen's constructor order) and
///   rotates body vectors into the world frame: a_world = R(q_world_body) a_body.
///   ROS messages and YAML files use x, y, z, w order (field names say so: `orientation_xyzw`).
/// - Input u (6): [F_body(3), tau_body(3)], the wrench applied at CM0 in body axes.
/// - Parameters theta (4): [m, Ixx, Iyy, Izz] (principal axes known).
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rattle {
namespace model {

constexpr int kNx = 13;  ///< full rigid-body state dimension
constexpr int kNu = 6;   ///< wrench dimension
constexpr int kNp = 4;   ///< estimated parameters [m, Ixx, Iyy, Izz]
constexpr int kNt = 6;   ///< translational state [r_world, v_world]

// Index of the first element of each block in the 13-state.
constexpr int kPos = 0;
constexpr int kVel = 3;
constexpr int kQuat = 6;  ///< qw at 6, qx 7, qy 8, qz 9
constexpr int kOmega = 10;

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using State = Eigen::Matrix<double, kNx, 1>;
using Input = Eigen::Matrix<double, kNu, 1>;
using Theta = Eigen::Matrix<double, kNp, 1>;
using StateJac = Eigen::Matrix<double, kNx, kNx>;       ///< d f / d x
using InputJac = Eigen::Matrix<double, kNx, kNu>;       ///< d f / d u
using ThetaJac = Eigen::Matrix<double, kNx, kNp>;       ///< d f / d theta
using TransState = Eigen::Matrix<double, kNt, 1>;       ///< [r_world, v_world]

/// Skew-symmetric cross-product matrix: skew(a) b = a x b.
inline Mat3 skew(const Vec3& a) {
  Mat3 s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

/// How far from 1 the norm of a quaternion that arrives from outside (a message, a request, a
/// config file) may be: within it the quaternion is a rotation, normalised on use; beyond it the
/// input is rejected. Single-precision writers and text round-trips stay far inside it.
constexpr double kUnitQuaternionTolerance = 1e-3;
/// True when q (any order of components) is finite with | |q| - 1 | <= kUnitQuaternionTolerance.
template <typename Derived>
inline bool isUnitQuaternion(const Eigen::MatrixBase<Derived>& q) {
  const double n = q.norm();
  return std::isfinite(n) && std::abs(n - 1.0) <= kUnitQuaternionTolerance;
}
inline bool isUnitQuaternion(const Eigen::Quaterniond& q) { return isUnitQuaternion(q.coeffs()); }

/// Quaternion (w-first 4-vector view of the state) to Eigen quaternion.
inline Eigen::Quaterniond quatFromState(const State& x) {
  return Eigen::Quaterniond(x(kQuat), x(kQuat + 1), x(kQuat + 2), x(kQuat + 3));
}
/// Writes an Eigen quaternion into the state's w-first block.
inline void setQuat(State& x, const Eigen::Quaterniond& q) {
  x(kQuat) = q.w();
  x(kQuat + 1) = q.x();
  x(kQuat + 2) = q.y();
  x(kQuat + 3) = q.z();
}

/// Builds a state from its blocks; q is normalised.
inline State makeState(const Vec3& r_world, const Vec3& v_world, const Eigen::Quaterniond& q_world_body,
                       const Vec3& omega_body) {
  State x;
  x.segment<3>(kPos) = r_world;
  x.segment<3>(kVel) = v_world;
  setQuat(x, q_world_body.normalized());
  x.segment<3>(kOmega) = omega_body;
  return x;
}

}  // namespace model
}  // namespace rattle
