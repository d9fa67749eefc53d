#pragma once
// Small statistics of the in-process flight loop (runner.cpp): a running correlation, the
// processor time of a scope and the conversion of a Theta into a summary's array. Private to
// rattle_mission/src.
#include <time.h>

#include <array>
#include <cmath>

#include "rattle/mission/runner.h"
#include "rattle/model/types.h"

namespace rattle {
namespace mission {
namespace detail {

/// Running Pearson correlation of two scalar series.
struct Correlation {
  double n{0}, sx{0}, sy{0}, sxx{0}, syy{0}, sxy{0};
  void add(double x, double y) {
    n += 1;
    sx += x;
    sy += y;
    sxx += x * x;
    syy += y * y;
    sxy += x * y;
  }
  double value() const {
    if (n < 2) return 0.0;
    const double vx = sxx - sx * sx / n, vy = syy - sy * sy / n;
    if (!(vx > 0.0) || !(vy > 0.0)) return 0.0;
    return (sxy - sx * sy / n) / std::sqrt(vx * vy);
  }
};

inline std::array<double, 4> arr(const model::Theta& v) { return {v(0), v(1), v(2), v(3)}; }

inline double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Adds the processor time of its scope to a component's statistics.
class Timed {
 public:
  explicit Timed(ComputeStats* s) : s_(s), t0_(threadCpuSeconds()) {}
  ~Timed() { s_->add(threadCpuSeconds() - t0_); }
  Timed(const Timed&) = delete;
  Timed& operator=(const Timed&) = delete;

 private:
  ComputeStats* s_;
  double t0_;
};

}  // namespace detail
}  // namespace mission
}  // namespace rattle
