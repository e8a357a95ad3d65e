#include "base/thread_pool.h"

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace rewardc::base {
namespace {

// Every index in [0, n) is visited exactly once, whatever n and thread count.
TEST(ThreadPool, CoversEveryIndexOnce) {
  for (int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.num_threads(), threads);
    for (int n : {0, 1, 2, 5, 64, 1001}) {
      std::vector<int> visits(n, 0);
      pool.ParallelFor(n, [&](int begin, int end) {
        EXPECT_LE(0, begin);
        EXPECT_LE(begin, end);
        EXPECT_LE(end, n);
        for (int i = begin; i < end; ++i) ++visits[i];
      });
      for (int i = 0; i < n; ++i) EXPECT_EQ(visits[i], 1) << "n " << n << " index " << i;
    }
  }
}

// The blocks are a pure function of (n, threads): the same sub-ranges every
// call, whichever thread runs them.
TEST(ThreadPool, BlocksAreDeterministic) {
  ThreadPool pool(2);
  auto blocks = [&] {
    std::vector<int> first_of(10, -1);
    pool.ParallelFor(10, [&](int begin, int end) {
      for (int i = begin; i < end; ++i) first_of[i] = begin;
    });
    return first_of;
  };
  const std::vector<int> once = blocks();
  for (int k = 0; k < 20; ++k) EXPECT_EQ(blocks(), once);
  // 10 indices in 2 x 4 blocks: two of two, then six of one
  EXPECT_EQ(pool.NumBlocks(10), 8);
  EXPECT_EQ(once, (std::vector<int>{0, 0, 2, 2, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(pool.NumBlocks(3), 3);  // fewer indices than blocks: one each
  int begin = -1, end = -1;
  pool.Block(3, 2, &begin, &end);
  EXPECT_EQ(begin, 2);
  EXPECT_EQ(end, 3);
}

TEST(ThreadPool, WorkersRunTheirInitOnce) {
  std::atomic<int> inits{0};
  ThreadPool pool(4, [&] { ++inits; });
  pool.ParallelFor(4, [](int, int) {});
  pool.ParallelFor(4, [](int, int) {});
  EXPECT_EQ(inits.load(), 3);  // the caller counts as one thread and runs no init
}

// Two blocks that can only finish together: one waits for the other to have
// run, which needs a second thread taking work while the first is busy.
TEST(ThreadPool, WorkersTakeBlocksWhileTheCallerIsBusy) {
  ThreadPool pool(2);
  std::atomic<bool> second_ran{false};
  std::atomic<bool> first_saw_it{false};
  std::vector<std::thread::id> ids(2);
  pool.ParallelFor(2, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      ids[i] = std::this_thread::get_id();
      if (i == 1) {
        second_ran = true;
        continue;
      }
      // a generous bound, so that a broken pool fails instead of hanging
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!second_ran && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::yield();
      }
      first_saw_it = second_ran.load();
    }
  });
  EXPECT_TRUE(first_saw_it);
  EXPECT_NE(ids[0], ids[1]);
}

// A long run of jobs, some workers waking late: every job still covers its
// range once, and no job sees a block of another.
TEST(ThreadPool, ManyShortJobsEachCoverTheirRange) {
  ThreadPool pool(3);
  for (int job = 0; job < 2000; ++job) {
    const int n = 1 + job % 13;
    std::vector<std::atomic<int>> visits(n);
    pool.ParallelFor(n, [&](int begin, int end) {
      for (int i = begin; i < end; ++i) visits[i].fetch_add(1);
    });
    for (int i = 0; i < n; ++i) ASSERT_EQ(visits[i].load(), 1) << "job " << job << " index " << i;
  }
}

TEST(ThreadPool, ZeroOrNegativeThreadCountRunsInline) {
  ThreadPool pool(0);
  EXPECT_EQ(pool.num_threads(), 1);
  int calls = 0;
  pool.ParallelFor(3, [&](int begin, int end) {
    EXPECT_EQ(begin, 0);
    EXPECT_EQ(end, 3);
    ++calls;
  });
  EXPECT_EQ(calls, 1);
}

}  // namespace
}  // namespace rewardc::base
