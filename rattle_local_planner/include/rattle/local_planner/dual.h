#pragma once
/// \file
/// Forward-mode automatic differentiation to second order for polynomial expressions: a scalar
/// carries its value, gradient and Hessian with respect to N seeded variables. Only +, -, * and
/// scaling by a double are provided, which is all the stage model needs (Euler's equations,
/// quaternion kinematics and the rotation are polynomials once the inertia is fixed).
/// Fixed-size storage: no allocation.
///
/// Speed (these run in the innermost loops of the planner's derivatives): a first-order Dual
/// carries no Hessian at all; results are written once (no zero fill before the products); the
/// arithmetic is plain loops over the coefficients, forced inline, which the compiler unrolls and
/// vectorises at every size (Eigen leaves sizes that are not a multiple of its packet scalar).
#include <Eigen/Core>

#if defined(__GNUC__)
#define RATTLE_DUAL_INLINE inline __attribute__((always_inline))
#else
#define RATTLE_DUAL_INLINE inline __attribute__((always_inline))
#endif

namespace rattle {
namespace local_planner {

namespace dual_detail {
/// The members of a Dual: value and gradient, and the Hessian when kSecond.
template <int N, bool kSecond>
struct Parts {
  static constexpr int kG = N;
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  double v;
  Vec g;
  Mat h;
};
/// First order: the gradient padded to an even length (a zero last entry when N is odd), so that
/// every operation on it runs in pairs of doubles.
template <int N>
struct Parts<N, false> {
  static constexpr int kG = N + (N & 1);
  using Vec = Eigen::Matrix<double, kG, 1>;
  double v;
  Vec g;
};
}  // namespace dual_detail

/// Value, gradient and (if kSecond) Hessian of a scalar with respect to N variables.
template <int N, bool kSecond = true>
struct Dual : dual_detail::Parts<N, kSecond> {
  using Base = dual_detail::Parts<N, kSecond>;
  using typename Base::Vec;
  using Base::g;
  using Base::kG;
  using Base::v;
  /// Marks a constructor that leaves the coefficients unset (the operators below write them all).
  struct Uninitialised {};

  RATTLE_DUAL_INLINE Dual() : Dual(0.0) {}
  RATTLE_DUAL_INLINE Dual(double c) {  // NOLINT: constants convert implicitly
    v = c;
    g.setZero();
    if constexpr (kSecond) this->h.setZero();
  }
  RATTLE_DUAL_INLINE explicit Dual(Uninitialised) {}
  /// The i-th seeded variable with the given value.
  static RATTLE_DUAL_INLINE Dual variable(double value, int i) {
    Dual d(value);
    d.g(i) = 1.0;
    return d;
  }
  RATTLE_DUAL_INLINE double* gd() { return g.data(); }
  RATTLE_DUAL_INLINE const double* gd() const { return g.data(); }
  RATTLE_DUAL_INLINE double* hd() { return this->h.data(); }
  RATTLE_DUAL_INLINE const double* hd() const { return this->h.data(); }
  static constexpr int kH = kSecond ? N * N : 0;

  RATTLE_DUAL_INLINE Dual& operator+=(const Dual& o) {
    v += o.v;
    for (int i = 0; i < kG; ++i) gd()[i] += o.gd()[i];
    if constexpr (kSecond) {
      for (int i = 0; i < kH; ++i) hd()[i] += o.hd()[i];
    }
    return *this;
  }
  RATTLE_DUAL_INLINE Dual& operator-=(const Dual& o) {
    v -= o.v;
    for (int i = 0; i < kG; ++i) gd()[i] -= o.gd()[i];
    if constexpr (kSecond) {
      for (int i = 0; i < kH; ++i) hd()[i] -= o.hd()[i];
    }
    return *this;
  }
  RATTLE_DUAL_INLINE Dual& operator*=(double c) {
    v *= c;
    for (int i = 0; i < kG; ++i) gd()[i] *= c;
    if constexpr (kSecond) {
      for (int i = 0; i < kH; ++i) hd()[i] *= c;
    }
    return *this;
  }
};

template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator+(const Dual<N, S>& a, const Dual<N, S>& b) {
  Dual<N, S> r{typename Dual<N, S>::Uninitialised{}};
  r.v = a.v + b.v;
  for (int i = 0; i < Dual<N, S>::kG; ++i) r.gd()[i] = a.gd()[i] + b.gd()[i];
  if constexpr (S) {
    for (int i = 0; i < Dual<N, S>::kH; ++i) r.hd()[i] = a.hd()[i] + b.hd()[i];
  }
  return r;
}
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator-(const Dual<N, S>& a, const Dual<N, S>& b) {
  Dual<N, S> r{typename Dual<N, S>::Uninitialised{}};
  r.v = a.v - b.v;
  for (int i = 0; i < Dual<N, S>::kG; ++i) r.gd()[i] = a.gd()[i] - b.gd()[i];
  if constexpr (S) {
    for (int i = 0; i < Dual<N, S>::kH; ++i) r.hd()[i] = a.hd()[i] - b.hd()[i];
  }
  return r;
}
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator*(const Dual<N, S>& a, double c) {
  Dual<N, S> r{typename Dual<N, S>::Uninitialised{}};
  r.v = a.v * c;
  for (int i = 0; i < Dual<N, S>::kG; ++i) r.gd()[i] = a.gd()[i] * c;
  if constexpr (S) {
    for (int i = 0; i < Dual<N, S>::kH; ++i) r.hd()[i] = a.hd()[i] * c;
  }
  return r;
}
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator*(double c, const Dual<N, S>& a) { return a * c; }
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator-(const Dual<N, S>& a) { return a * -1.0; }
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator+(Dual<N, S> a, double c) {
  a.v += c;
  return a;
}
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator+(double c, Dual<N, S> a) { return a + c; }
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator-(Dual<N, S> a, double c) {
  a.v -= c;
  return a;
}
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator-(double c, const Dual<N, S>& a) { return (-a) + c; }
/// Product rule to second order: (ab)'' = a b'' + b a'' + a' b'^T + b' a'^T.
template <int N, bool S>
RATTLE_DUAL_INLINE Dual<N, S> operator*(const Dual<N, S>& a, const Dual<N, S>& b) {
  Dual<N, S> r{typename Dual<N, S>::Uninitialised{}};
  const double av = a.v, bv = b.v;
  r.v = av * bv;
  const double* ag = a.gd();
  const double* bg = b.gd();
  for (int i = 0; i < Dual<N, S>::kG; ++i) r.gd()[i] = av * bg[i] + bv * ag[i];
  if constexpr (S) {
    // Column-major: h(i, j) at i + N j.
    const double* ah = a.hd();
    const double* bh = b.hd();
    double* rh = r.hd();
    for (int j = 0; j < N; ++j) {
      const double agj = ag[j], bgj = bg[j];
      for (int i = 0; i < N; ++i) rh[i + N * j] = av * bh[i + N * j] + bv * ah[i + N * j] + ag[i] * bgj + bg[i] * agj;
    }
  }
  return r;
}

inline double valueOf(double x) { return x; }
template <int N, bool S>
double valueOf(const Dual<N, S>& x) { return x.v; }

}  // namespace local_planner
}  // namespace rattle
