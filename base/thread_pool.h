// A fixed set of worker threads that split a range of indices between them.
//
// Consumes: a range [0, n) and a function over a contiguous sub-range.
// Produces: the function applied to every index, with the calling thread
// taking a share of the work. Used to step a batch of independent envs; the
// split is a pure function of (n, thread count), and since each env's work
// touches only that env's data the results do not depend on the split.
#pragma once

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
  // job (e.g. to allocate a physics engine's per-thread data).
  explicit ThreadPool(int num_threads, std::function<void()> thread_init = {});
  ~ThreadPool();

  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }

  // Calls fn(begin, end) on disjoint sub-ranges covering [0, n) and returns
  // when all of them are done. Not reentrant: one ParallelFor at a time.
  void ParallelFor(int n, const std::function<void(int begin, int end)>& fn);

 private:
  void WorkerLoop(int worker);
  // The chunk of [0, n) assigned to part p of num_threads_ parts.
  void Chunk(int n, int part, int* begin, int* end) const;

  int num_threads_ = 1;
  std::vector<std::thread> workers_;  // (num_threads - 1)

  std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable work_done_;
  const std::function<void(int, int)>* job_ = nullptr;  // the current job, while one runs
  int job_n_ = 0;
  long generation_ = 0;  // bumped once per job so each worker runs it once
  int pending_ = 0;      // workers still busy with the current job
  bool stopping_ = false;
};

}  // namespace rewardc::base
