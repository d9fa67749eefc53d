#pragma once
/// The time one solve may take, on the clock the caller chooses: the wall clock (the default: a
/// solve ends when its replan is due) or the calling thread's CPU time (under a timing profile,
/// where the node holds each result for factor x the thread's CPU time, so that a solve gets the
/// iterations the emulated computer would give it whatever else this machine runs).
#include <chrono>
#include <ctime>
#include <limits>

namespace rattle {
namespace local_planner {

enum class BudgetClock { kWall, kThreadCpu };

class SolveBudget {
 public:
  /// Starts now; `seconds` <= 0 expires at once, +inf never.
  SolveBudget(double seconds, BudgetClock clock) : seconds_(seconds), clock_(clock), t0_(now()) {}
  static SolveBudget unlimited() { return SolveBudget(std::numeric_limits<double>::infinity(), BudgetClock::kWall); }

  /// Seconds spent since the start, on the budget's clock.
  double elapsed() const { return now() - t0_; }
  bool expired() const { return !(elapsed() < seconds_); }
  BudgetClock clock() const { return clock_; }

 private:
  double now() const {
    if (clock_ == BudgetClock::kThreadCpu) {
      timespec ts{};
      if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) == 0)
        return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }

  double seconds_;
  BudgetClock clock_;
  double t0_;
};

}  // namespace local_planner
}  // namespace rattle
