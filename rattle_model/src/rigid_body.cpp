#include "rattle/model/rigid_body.h"

#include <Eigen/LU>

#include "rattle/model/rigid_body_rates.h"
#include "rattle/model/rk4.h"

namespace rattle {
namespace model {

Vec3 rotate(const Vec4& q, const Vec3& v) {
  Vec3 out;
  rotateQuadratic(q.data(), v.data(), out.data());
  return out;
}

Eigen::Matrix<double, 3, 4> rotateJacobianQuat(const Vec4& q, const Vec3& v) {
  const double w = q(0);
  const Vec3 qv = q.tail<3>();
  Eigen::Matrix<double, 3, 4> J;
  J.col(0) = 2.0 * w * v + 2.0 * qv.cross(v);
  J.rightCols<3>() = -2.0 * v * qv.transpose() + 2.0 * qv.dot(v) * Mat3::Identity() + 2.0 * qv * v.transpose() -
                     2.0 * w * skew(v);
  return J;
}

namespace {

struct MassMatrix {
  Mat6 M;
  Mat6 Minv;
  Mat3 J;  // I_CM - m [c]x [c]x
  bool offset{false};
  CmOffsetTerms terms;  // the rates' form of J and M^-1 when offset
};

MassMatrix massMatrix(const Theta& th, const Vec3& c) {
  MassMatrix mm;
  const double m = th(0);
  const Mat3 C = skew(c);
  mm.J = th.tail<3>().asDiagonal();
  mm.J -= m * C * C;
  mm.M.topLeftCorner<3, 3>() = m * Mat3::Identity();
  mm.M.topRightCorner<3, 3>() = -m * C;
  mm.M.bottomLeftCorner<3, 3>() = m * C;
  mm.M.bottomRightCorner<3, 3>() = mm.J;
  if (c.isZero(0.0)) {
    mm.Minv.setZero();
    mm.Minv.topLeftCorner<3, 3>() = Mat3::Identity() / m;
    mm.Minv.bottomRightCorner<3, 3>() = th.tail<3>().cwiseInverse().asDiagonal();
  } else {
    mm.Minv = mm.M.inverse();
    mm.offset = true;
    mm.terms.mass = m;
    for (int i = 0; i < 3; ++i) mm.terms.c[i] = c(i);
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(mm.terms.J) = mm.J;
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(mm.terms.Minv) = mm.Minv;
  }
  return mm;
}

}  // namespace

State dynamics(const State& x, const Input& u, const Theta& theta, const Vec3& c) {
  return dynamics(x, u, theta, c, nullptr, nullptr, nullptr);
}

State dynamics(const State& x, const Input& u, const Theta& th, const Vec3& c, StateJac* A, InputJac* B,
               ThetaJac* G) {
  const Vec4 q = x.segment<4>(kQuat);
  const Vec3 w = x.segment<3>(kOmega);
  const double m = th(0);
  const MassMatrix mm = massMatrix(th, c);

  State f;
  Vec6 z;  // [a_body, omegadot_body]
  rigidBodyRates(x.data(), u.data(), 1.0 / m, th.data() + 1, f.data(), mm.offset ? &mm.terms : nullptr, z.data());
  const Vec3 a_body = z.head<3>();
  const Vec3 Jw = mm.J * w;

  if (A == nullptr && B == nullptr && G == nullptr) {
    return f;
  }
  // R(q) as a matrix: columns are rotations of the unit vectors.
  Mat3 R;
  for (int i = 0; i < 3; ++i) {
    R.col(i) = rotate(q, Vec3::Unit(i));
  }
  if (A != nullptr) {
    A->setZero();
    A->block<3, 3>(kPos, kVel) = Mat3::Identity();
    // db/dw
    Eigen::Matrix<double, 6, 3> dbdw;
    dbdw.topRows<3>() = -m * (w.dot(c) * Mat3::Identity() + w * c.transpose() - 2.0 * c * w.transpose());
    dbdw.bottomRows<3>() = -(skew(w) * mm.J - skew(Jw));
    const Eigen::Matrix<double, 6, 3> dzdw = mm.Minv * dbdw;
    A->block<3, 4>(kVel, kQuat) = rotateJacobianQuat(q, a_body);
    A->block<3, 3>(kVel, kOmega) = R * dzdw.topRows<3>();
    Eigen::Matrix4d dqdq;
    dqdq << 0.0, -w.transpose(), w, -skew(w);
    A->block<4, 4>(kQuat, kQuat) = 0.5 * dqdq;
    Eigen::Matrix<double, 4, 3> dqdw;
    dqdw.row(0) = -q.tail<3>().transpose();
    dqdw.bottomRows<3>() = q(0) * Mat3::Identity() + skew(q.tail<3>());
    A->block<4, 3>(kQuat, kOmega) = 0.5 * dqdw;
    A->block<3, 3>(kOmega, kOmega) = dzdw.bottomRows<3>();
  }
  if (B != nullptr) {
    B->setZero();
    B->block<3, 6>(kVel, 0) = R * mm.Minv.topRows<3>();
    B->block<3, 6>(kOmega, 0) = mm.Minv.bottomRows<3>();
  }
  if (G != nullptr) {
    G->setZero();
    const Mat3 C = skew(c);
    Eigen::Matrix<double, 6, 4> dz;
    // d/dm: db/dm - dM/dm z
    Vec6 dbdm;
    dbdm.head<3>() = -w.cross(w.cross(c));
    dbdm.tail<3>() = w.cross(C * C * w);  // -w x (dJ/dm w), dJ/dm = -C C
    Mat6 dMdm;
    dMdm << Mat3::Identity(), -C, C, -C * C;
    dz.col(0) = mm.Minv * (dbdm - dMdm * z);
    for (int i = 0; i < 3; ++i) {
      Vec6 dbdI = Vec6::Zero();
      dbdI.tail<3>() = -w.cross(Vec3::Unit(i) * w(i));
      Vec6 dMz = Vec6::Zero();
      dMz(3 + i) = z(3 + i);
      dz.col(1 + i) = mm.Minv * (dbdI - dMz);
    }
    G->block<3, 4>(kVel, 0) = R * dz.topRows<3>();
    G->block<3, 4>(kOmega, 0) = dz.bottomRows<3>();
  }
  return f;
}

State rk4Step(const State& x, const Input& u, const Theta& th, double h, const Vec3& c, StateJac* Ad,
              InputJac* Bd, ThetaJac* Gd) {
  const bool jac = Ad != nullptr || Bd != nullptr || Gd != nullptr;
  StateJac A[4];
  InputJac B[4];
  ThetaJac G[4];
  State out;
  rk4Step<kNx>(x.data(), h,
               [&](int s, const double* y, double* k) {
                 const State ys = Eigen::Map<const State>(y);
                 Eigen::Map<State> ks(k);
                 ks = jac ? dynamics(ys, u, th, c, &A[s], Bd != nullptr ? &B[s] : nullptr,
                                     Gd != nullptr ? &G[s] : nullptr)
                          : dynamics(ys, u, th, c);
               },
               out.data());
  if (Ad != nullptr) *Ad = StateJac::Identity() + rk4Sensitivity(A, A, h);
  if (Bd != nullptr) *Bd = rk4Sensitivity(A, B, h);
  if (Gd != nullptr) *Gd = rk4Sensitivity(A, G, h);
  return out;
}

void normalizeQuat(State& x) {
  const double n = x.segment<4>(kQuat).norm();
  if (n > 0.0) {
    x.segment<4>(kQuat) /= n;
  }
}

State rk4Integrate(const State& x0, const Input& u, const Theta& th, double duration, int steps,
                   const Vec3& c) {
  State x = x0;
  const double h = duration / steps;
  for (int i = 0; i < steps; ++i) {
    x = rk4Step(x, u, th, h, c);
    normalizeQuat(x);
  }
  return x;
}

double kineticEnergy(const State& x, const RigidBodyParams& p) {
  const Vec3 w = x.segment<3>(kOmega);
  return 0.5 * p.mass * x.segment<3>(kVel).squaredNorm() + 0.5 * w.dot(p.inertia_diag.cwiseProduct(w));
}

Vec3 angularMomentumWorld(const State& x, const RigidBodyParams& p) {
  const Vec3 w = x.segment<3>(kOmega);
  return rotate(x.segment<4>(kQuat), p.inertia_diag.cwiseProduct(w));
}

}  // namespace model
}  // namespace rattle
