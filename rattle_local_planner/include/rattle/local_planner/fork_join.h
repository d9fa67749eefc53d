#pragma once
/// \file
/// One helper thread for fork-join parallelism inside a structured solve (settings' solver.threads
/// = 2): the solver forks a job (half of the stages' Jacobian or Hessian entries), does its own
/// share, then joins. The jobs of one solve follow each other within a fraction of a millisecond,
/// and waking a sleeping thread cost about as much as a job on this (virtual) machine, so the
/// helper polls for the next job for kSpinSeconds after each one and only then sleeps (a condition
/// variable: no core is held while the planner is idle). A disabled ForkJoin (no thread) runs each job where join() is
/// called, so code written for it also runs, with the same results, on one thread. Not
/// thread-safe: one caller.
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

namespace rattle {
namespace local_planner {

class ForkJoin {
 public:
  /// How long the helper polls for the next job before it sleeps.
  static constexpr double kSpinSeconds = 2e-3;

  /// With a helper thread when `threaded`, else jobs run inline at join().
  explicit ForkJoin(bool threaded);
  ~ForkJoin();
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;

  bool threaded() const { return thread_.joinable(); }
  /// Starts `job` (a callable, kept by reference: it must outlive join()). One job at a time.
  template <class F>
  void fork(F& job) {
    start(&ForkJoin::invoke<F>, &job);
  }
  /// Waits for the forked job (or runs it here when not threaded). Exceptions thrown by the job
  /// are rethrown here.
  void join();
  /// `job` on the helper and `own` here, both finished on return (also when `own` throws: the
  /// helper's job may refer to the caller's locals).
  template <class F, class G>
  void both(F& job, G&& own) {
    fork(job);
    try {
      own();
    } catch (...) {
      try {
        join();
      } catch (...) {
      }
      throw;
    }
    join();
  }

 private:
  template <class F>
  static void invoke(void* job) {
    (*static_cast<F*>(job))();
  }
  void start(void (*fn)(void*), void* ctx);
  std::exception_ptr runJob();  ///< the job, its exception (or null)
  void loop();

  enum State : int { kIdle = 0, kPosted = 1, kDone = 2 };
  std::atomic<int> state_{kIdle};
  bool pending_{false};  ///< a job was forked and has not been joined (the caller's view)
  void (*fn_)(void*){nullptr};
  void* ctx_{nullptr};
  std::exception_ptr error_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  bool sleeping_{false};  ///< the helper waits on wake_ (under mutex_)
  bool waiting_{false};   ///< the caller waits on done_ (under mutex_)
  bool stop_{false};
  std::thread thread_;
};

}  // namespace local_planner
}  // namespace rattle
