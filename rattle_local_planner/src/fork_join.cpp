#include "rattle/local_planner/fork_join.h"

#include <chrono>
#include <stdexcept>

namespace rattle {
namespace local_planner {

namespace {
using Clock = std::chrono::steady_clock;
/// Polls `done` for up to `seconds`; true when it held. Each poll yields the core, so that other
/// threads ready to run (the other nodes, missions run side by side) are not kept waiting.
template <class Pred>
bool pollFor(double seconds, Pred done) {
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  for (int i = 0;; ++i) {
    if (done()) return true;
    std::this_thread::yield();
    if ((i & 15) == 15 && Clock::now() >= until) return done();
  }
}
}  // namespace

ForkJoin::ForkJoin(bool threaded) {
  if (threaded) thread_ = std::thread(&ForkJoin::loop, this);
}

ForkJoin::~ForkJoin() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void ForkJoin::start(void (*fn)(void*), void* ctx) {
  if (pending_) throw std::logic_error("ForkJoin::fork: the previous job was not joined");
  fn_ = fn;
  ctx_ = ctx;
  error_ = nullptr;
  pending_ = true;
  if (!thread_.joinable()) return;
  state_.store(kPosted, std::memory_order_release);
  std::lock_guard<std::mutex> lock(mutex_);
  if (sleeping_) wake_.notify_one();
}

void ForkJoin::join() {
  if (!pending_) return;
  pending_ = false;
  if (!thread_.joinable()) {
    std::exception_ptr e = runJob();
    if (e) std::rethrow_exception(e);
    return;
  }
  auto finished = [this] { return state_.load(std::memory_order_acquire) == kDone; };
  if (!pollFor(kSpinSeconds, finished)) {
    std::unique_lock<std::mutex> lock(mutex_);
    waiting_ = true;
    done_.wait(lock, finished);
    waiting_ = false;
  }
  state_.store(kIdle, std::memory_order_relaxed);
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

std::exception_ptr ForkJoin::runJob() {
  try {
    fn_(ctx_);
  } catch (...) {
    return std::current_exception();
  }
  return nullptr;
}

void ForkJoin::loop() {
  auto posted = [this] { return state_.load(std::memory_order_acquire) == kPosted; };
  for (;;) {
    if (!pollFor(kSpinSeconds, posted)) {
      std::unique_lock<std::mutex> lock(mutex_);
      sleeping_ = true;
      wake_.wait(lock, [&] { return stop_ || posted(); });
      sleeping_ = false;
      if (stop_) return;
    }
    error_ = runJob();
    state_.store(kDone, std::memory_order_release);
    std::lock_guard<std::mutex> lock(mutex_);
    if (waiting_) done_.notify_one();
  }
}

}  // namespace local_planner
}  // namespace rattle
