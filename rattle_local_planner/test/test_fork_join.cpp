// ForkJoin: a forked job runs on the helper thread (or inline at join() without one), join() waits
// for it and passes its exception on, and a second fork before join() is refused.
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "rattle/local_planner/fork_join.h"

using rattle::local_planner::ForkJoin;

TEST(ForkJoin, RunsTheJobOnItsThreadOrInlineAtJoin) {
  for (const bool threaded : {true, false}) {
    ForkJoin fj(threaded);
    EXPECT_EQ(fj.threaded(), threaded);
    for (int round = 0; round < 50; ++round) {
      std::thread::id ran_on;
      std::atomic<int> runs{0};
      auto job = [&]() {
        ran_on = std::this_thread::get_id();
        ++runs;
      };
      fj.fork(job);
      if (!threaded) {
        EXPECT_EQ(runs.load(), 0) << "without a thread the job waits for join()";
      }
      fj.join();
      EXPECT_EQ(runs.load(), 1);
      if (threaded) {
        EXPECT_NE(ran_on, std::this_thread::get_id());
      } else {
        EXPECT_EQ(ran_on, std::this_thread::get_id());
      }
      fj.join();  // nothing pending: returns at once
      EXPECT_EQ(runs.load(), 1);
    }
  }
}

TEST(ForkJoin, BothSharesOverlapOnTwoThreads) {
  // The helper's share and the caller's run at the same time: each waits until the other has
  // started (a deadlock, caught by the timeout, if they did not overlap).
  ForkJoin fj(true);
  std::atomic<bool> helper_started{false}, caller_started{false};
  bool helper_saw_caller = false;
  auto job = [&]() {
    helper_started = true;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!caller_started && std::chrono::steady_clock::now() < until) std::this_thread::yield();
    helper_saw_caller = caller_started;
  };
  fj.fork(job);
  caller_started = true;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!helper_started && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  fj.join();
  EXPECT_TRUE(helper_started.load());
  EXPECT_TRUE(helper_saw_caller);
}

TEST(ForkJoin, JoinRethrowsAndASecondForkIsRefused) {
  for (const bool threaded : {true, false}) {
    ForkJoin fj(threaded);
    auto bad = []() { throw std::runtime_error("job failed"); };
    fj.fork(bad);
    EXPECT_THROW(fj.join(), std::runtime_error);
    // Usable after an exception.
    int x = 0;
    auto good = [&]() { x = 7; };
    fj.fork(good);
    EXPECT_THROW(fj.fork(good), std::logic_error);
    fj.join();
    EXPECT_EQ(x, 7);
  }
}

TEST(ForkJoin, BothFinishesTheHelpersJobWhenTheCallersShareThrows) {
  for (const bool threaded : {true, false}) {
    ForkJoin fj(threaded);
    std::atomic<bool> finished{false};
    auto job = [&]() {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      finished = true;
    };
    EXPECT_THROW(fj.both(job, []() { throw std::runtime_error("own share failed"); }), std::runtime_error);
    if (threaded) {
      EXPECT_TRUE(finished.load()) << "both() returned before the helper's job ended";
    }
    // Usable afterwards.
    int a = 0, b = 0;
    auto set_a = [&]() { a = 1; };
    fj.both(set_a, [&]() { b = 2; });
    EXPECT_EQ(a, 1);
    EXPECT_EQ(b, 2);
  }
}
