#pragma once
/// \file
/// Loop timing shared by every node: compute time per cycle, deadline misses, and the emulation of
/// a slower flight computer (timing profile, config/timing/*.yaml). A cycle that took t seconds on
/// this machine takes `factor * t` on the emulated computer. With a mission clock (ROS time, which
/// is simulated time in the demo) the result is held until `start + factor * t` of mission time,
/// so the rest of the graph sees the robot's latency at any real-time factor; without one the
/// timer sleeps `(factor - 1) * t` of wall time.
/// Compute time: wall time at factor 1 (what the host really took); under a profile (factor > 1) the
/// loop thread's CPU time, so that other processes on a shared host do not count as compute and get
/// multiplied (start() and stop() on the same thread; record() takes a time measured elsewhere).
/// Not thread-safe: one LoopTimer per loop.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>

#include <time.h>

namespace rattle {
namespace model {

class LoopTimer {
 public:
  using Clock = std::chrono::steady_clock;
  /// Mission time now (s).
  using MissionClock = std::function<double()>;
  /// Blocks until the mission time reaches the argument (s) or the node stops; returns the mission
  /// clock's resolution (s, 0 if unknown).
  using WaitUntil = std::function<double(double)>;
  /// Called on a deadline miss with the emulated compute time and the deadline (s).
  using OnMiss = std::function<void(double emulated_s, double deadline_s)>;

  /// \param deadline_s budget per cycle (s) on the emulated computer; a longer cycle is a deadline miss.
  /// \param factor >= 1: compute-time factor of the emulated computer; 1 runs at this machine's speed.
  explicit LoopTimer(double deadline_s = 0.0, double factor = 1.0)
      : deadline_s_(deadline_s), factor_(std::max(1.0, factor)) {}

  /// The loop's own deadline (its config); a profile deadline (setProfileDeadline) takes precedence.
  void setDeadline(double s) { deadline_s_ = s; }
  /// The deadline on the emulated computer (timing profile); 0 leaves the loop's own.
  void setProfileDeadline(double s) { profile_deadline_s_ = s; }
  void setSlowdown(double f) { factor_ = std::max(1.0, f); }
  void setFactor(double f) { setSlowdown(f); }
  /// Holds each result in mission time (see the file comment). Both must be callable or both empty.
  void setMissionClock(MissionClock now, WaitUntil wait_until) {
    mission_now_ = std::move(now);
    wait_until_ = std::move(wait_until);
  }
  void setOnMiss(OnMiss f) { on_miss_ = std::move(f); }
  /// The computer the loop runs on (timing profile), for reports.
  void setComputer(std::string c) { computer_ = std::move(c); }
  const std::string& computer() const { return computer_; }

  /// Starts a cycle: the wall clock and, with a mission clock, the mission time its inputs were taken.
  void start() {
    t0_ = Clock::now();
    cpu0_ = threadCpuSeconds();
    if (mission_now_) {
      const double m = mission_now_();
      observe(m);
      if (started_ && m > m0_) {
        period_sum_s_ += m - m0_;
        ++periods_;
      }
      m0_ = m;
    }
    started_ = true;
  }
  /// Ends a cycle: records the compute time, counts a miss, applies the emulated latency. Returns the
  /// emulated compute time in seconds.
  double stop() { return record(elapsed()); }
  /// Like stop() but does not wait: the caller holds the result until releaseTime() itself (a loop
  /// that must keep serving other work meanwhile, e.g. the wrench output beside the MPC).
  double stopDeferred() { return record(elapsed(), false); }
  /// Mission time (s) at which the last cycle's result is due: its start + factor x compute.
  double releaseTime() const { return m0_ + last_s_; }
  /// Whether the last cycle's result is due at mission time `now` (after stopDeferred()): at once with
  /// factor 1, else from the first clock step nearer its release time than half a step (the step is
  /// learnt from the times seen here).
  bool due(double now) {
    observe(now);
    return factor_ <= 1.0 || now >= releaseTime() - 0.5 * resolution_;
  }
  /// The mission clock's resolution learnt so far (s; 0: unknown).
  double resolution() const { return resolution_; }
  /// Records a cycle whose host compute time (s) was measured elsewhere (e.g. by a solver's own
  /// clock), like stop(). With a mission clock the hold counts from the last start().
  double record(double host_s, bool wait = true) {
    const double dt = factor_ * host_s;
    if (wait && factor_ > 1.0) {
      if (mission_now_ && wait_until_ && started_) {
        const double release = m0_ + dt;
        const double resolution = wait_until_(release);
        if (resolution > 0.0 && (resolution_ == 0.0 || resolution < resolution_)) resolution_ = resolution;
        // The host took longer in mission time than the emulated computer would (real-time factor
        // above the compute factor, or a loaded host): the result is late by this much. Within the
        // mission clock's resolution (or a millisecond) it is not late.
        const double late = mission_now_() - release;
        if (late > std::max(1e-3, resolution)) {
          ++late_;
          late_max_s_ = std::max(late_max_s_, late);
        }
      } else {
        std::this_thread::sleep_for(std::chrono::duration<double>(dt - host_s));
      }
    }
    host_last_s_ = host_s;
    host_max_s_ = std::max(host_max_s_, host_s);
    host_sum_s_ += host_s;
    last_s_ = dt;
    max_s_ = std::max(max_s_, dt);
    sum_s_ += dt;
    ++cycles_;
    const double deadline_s = deadline();
    if (deadline_s > 0.0 && dt > deadline_s) {
      ++misses_;
      overrun_max_s_ = std::max(overrun_max_s_, dt - deadline_s);
      if (on_miss_) on_miss_(dt, deadline_s);
    }
    return dt;
  }

  /// Emulated compute time (factor x host) of the last cycle, its maximum and mean (s).
  double last() const { return last_s_; }
  double max() const { return max_s_; }
  double mean() const { return cycles_ ? sum_s_ / static_cast<double>(cycles_) : 0.0; }
  /// Compute time measured on this machine (s).
  double hostLast() const { return host_last_s_; }
  double hostMax() const { return host_max_s_; }
  double hostMean() const { return cycles_ ? host_sum_s_ / static_cast<double>(cycles_) : 0.0; }
  /// Mean mission time between cycle starts (s; 0 before two cycles or without a mission clock).
  double meanPeriod() const { return periods_ ? period_sum_s_ / static_cast<double>(periods_) : 0.0; }
  double factor() const { return factor_; }
  /// Whether compute time is the loop thread's CPU time (under a profile) rather than wall time.
  bool measuresThreadCpu() const { return factor_ > 1.0; }
  std::uint64_t cycles() const { return cycles_; }
  std::uint64_t deadlineMisses() const { return misses_; }
  /// Largest emulated compute time beyond the deadline (s).
  double overrunMax() const { return overrun_max_s_; }
  /// Cycles whose result left later in mission time than factor x compute, and by how much at most.
  std::uint64_t lateResults() const { return late_; }
  double lateMax() const { return late_max_s_; }
  double deadline() const { return profile_deadline_s_ > 0.0 ? profile_deadline_s_ : deadline_s_; }

 private:
  static double threadCpuSeconds() {
    timespec ts{};
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return -1.0;
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  /// The compute time of the cycle since start(): see the file comment.
  double elapsed() const {
    const double wall = std::chrono::duration<double>(Clock::now() - t0_).count();
    if (!measuresThreadCpu()) return wall;
    const double cpu = threadCpuSeconds();
    return cpu >= 0.0 && cpu0_ >= 0.0 ? cpu - cpu0_ : wall;
  }
  void observe(double m) {
    if (m > seen_ && seen_ > 0.0 && (resolution_ == 0.0 || m - seen_ < resolution_)) resolution_ = m - seen_;
    seen_ = std::max(seen_, m);
  }

  double deadline_s_;
  double profile_deadline_s_{0.0};
  double factor_;
  MissionClock mission_now_;
  WaitUntil wait_until_;
  OnMiss on_miss_;
  std::string computer_{"host"};
  Clock::time_point t0_{Clock::now()};
  double cpu0_{0.0};
  bool started_{false};
  double m0_{0.0};
  double seen_{0.0}, resolution_{0.0};
  double period_sum_s_{0.0};
  std::uint64_t periods_{0};
  double last_s_{0.0}, max_s_{0.0}, sum_s_{0.0};
  double host_last_s_{0.0}, host_max_s_{0.0}, host_sum_s_{0.0};
  double overrun_max_s_{0.0};
  std::uint64_t cycles_{0};
  std::uint64_t misses_{0};
  std::uint64_t late_{0};
  double late_max_s_{0.0};
};

}  // namespace model
}  // namespace rattle
