// A fixed set of worker threads that split a range of indices between them.
//
// Consumes: a range [0, n) and a function over a contiguous sub-range.
// Produces: the function applied to every index, with the calling thread
// taking a share of the work. Used to step a batch of independent envs and to
// compute a minibatch's gradient chunks.
//
// The range is cut into blocks (a pure function of n and the thread count:
// the same blocks every call), which the threads take one after another
// until none is left. Which thread runs which block depends on timing, so
// callers make each index's work independent of the others (each env, each
// gradient chunk writes only its own data); the results then do not depend
// on the thread count or on the machine's load. Taking blocks, rather than
// owning a fixed share, matters on a busy machine: when a worker is not
// scheduled, the caller does its share instead of waiting for it, and a
// worker that wakes after every block is taken is not waited for.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rewardc::base {

class ThreadPool {
 public:
  // num_threads counts the caller: 1 runs everything inline, without any
  // worker. thread_init, if set, runs once on every worker before its first
  // job (e.g. to allocate a physics engine's per-thread data); the
  // constructor returns when every worker has run it.
  explicit ThreadPool(int num_threads, std::function<void()> thread_init = {});
  ~ThreadPool();

  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }

  // Blocks per thread: enough that an early finisher finds work left.
  static constexpr int kBlocksPerThread = 4;

  // Calls fn(begin, end) on disjoint sub-ranges covering [0, n) and returns
  // when all of them are done. Not reentrant: one ParallelFor at a time.
  void ParallelFor(int n, const std::function<void(int begin, int end)>& fn);

  // The sub-range of block b of ParallelFor(n): near-equal contiguous blocks,
  // min(n, kBlocksPerThread * num_threads) of them (n blocks of one index when
  // fewer), the first ones one index longer.
  int NumBlocks(int n) const;
  void Block(int n, int b, int* begin, int* end) const;

 private:
  void WorkerLoop();
  // Takes blocks of the current job until none is left.
  void RunBlocks(const std::function<void(int, int)>& fn, int n, int blocks);

  int num_threads_ = 1;
  std::vector<std::thread> workers_;  // (num_threads - 1)

  std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable work_done_;
  const std::function<void(int, int)>* job_ = nullptr;  // the current job, while one is open
  int job_n_ = 0;
  int job_blocks_ = 0;
  std::atomic<int> next_block_{0};  // the next block to take
  long generation_ = 0;             // bumped once per job so each worker looks at it once
  bool job_open_ = false;           // workers may still join the current job
  int active_ = 0;                  // workers running blocks of the current job
  int started_ = 0;                 // workers past their thread_init
  bool stopping_ = false;
};

}  // namespace rewardc::base
