#include "rattle/local_planner/fork_join.h"

#include <exception>
#include <stdexcept>

namespace rattle {
namespace local_planner {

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
  std::unique_lock<std::mutex> lock(mutex_);
  if (pending_) throw std::logic_error("ForkJoin::fork: the previous job was not joined");
  fn_ = fn;
  ctx_ = ctx;
  pending_ = true;
  running_ = thread_.joinable();
  error_ = nullptr;
  lock.unlock();
  if (thread_.joinable()) wake_.notify_one();
}

void ForkJoin::join() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!pending_) return;
  if (thread_.joinable()) {
    done_.wait(lock, [this] { return !running_; });
  } else {
    lock.unlock();
    std::exception_ptr err = runJob();
    lock.lock();
    error_ = err;
  }
  pending_ = false;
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
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || running_; });
    if (stop_) return;
    lock.unlock();
    std::exception_ptr err = runJob();
    lock.lock();
    error_ = err;
    running_ = false;
    done_.notify_one();
  }
}

}  // namespace local_planner
}  // namespace rattle
