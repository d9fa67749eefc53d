#pragma once
/// \file
/// One helper thread for fork-join parallelism inside a structured solve (settings' solver.threads
/// = 2): the solver forks a job (the Hessian while it evaluates the rest of the NLP; half of the
/// Fisher border's columns while it solves the other half), does its own share, then joins. The
/// thread sleeps between jobs (a condition variable): no core is held while the planner is idle.
/// A disabled ForkJoin (no thread) runs each job where join() is called, so code written for it
/// also runs, in the same order of results, on one thread. Not thread-safe: one caller.
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

namespace rattle {
namespace local_planner {

class ForkJoin {
 public:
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

 private:
  template <class F>
  static void invoke(void* job) {
    (*static_cast<F*>(job))();
  }
  void start(void (*fn)(void*), void* ctx);
  std::exception_ptr runJob();  ///< the job, its exception (or null)
  void loop();

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  void (*fn_)(void*){nullptr};
  void* ctx_{nullptr};
  bool pending_{false};  ///< a job was forked and has not been joined
  bool running_{false};  ///< the helper holds the job
  bool stop_{false};
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace local_planner
}  // namespace rattle
