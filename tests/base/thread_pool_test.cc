#include "base/thread_pool.h"

#include <atomic>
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

// The split is a pure function of (n, threads): the same chunks every call.
TEST(ThreadPool, SplitIsDeterministic) {
  ThreadPool pool(3);
  auto chunks = [&] {
    std::vector<int> first_of(10, -1);
    pool.ParallelFor(10, [&](int begin, int end) {
      for (int i = begin; i < end; ++i) first_of[i] = begin;
    });
    return first_of;
  };
  const std::vector<int> once = chunks();
  for (int k = 0; k < 20; ++k) EXPECT_EQ(chunks(), once);
  EXPECT_EQ(once, (std::vector<int>{0, 0, 0, 0, 4, 4, 4, 7, 7, 7}));
}

TEST(ThreadPool, WorkersRunTheirInitOnceAndShareTheWork) {
  std::atomic<int> inits{0};
  ThreadPool pool(4, [&] { ++inits; });
  std::vector<std::thread::id> ids(4);
  pool.ParallelFor(4, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) ids[i] = std::this_thread::get_id();
  });
  pool.ParallelFor(4, [](int, int) {});
  EXPECT_EQ(inits.load(), 3);  // the caller counts as one thread and runs no init
  EXPECT_EQ(ids[0], std::this_thread::get_id());
  for (int i = 1; i < 4; ++i) EXPECT_NE(ids[i], ids[0]);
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
