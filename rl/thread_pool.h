// A fixed set of worker threads running ParallelFor over task indices.
//
// Tasks are handed out dynamically, so which thread runs a task varies; the
// callers keep results deterministic by writing each task's output to its
// own slot and combining the slots in index order afterwards.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rewardc::rl {

class ThreadPool {
 public:
  // num_threads counts the calling thread: 1 runs everything inline.
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs fn(i) for i in [0, n) and returns when all are done.
  void ParallelFor(int n, const std::function<void(int)>& fn);

 private:
  void WorkerLoop();
  // Claims and runs tasks of the current job until none are left.
  void RunTasks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;  // a job was posted, or shutdown
  std::condition_variable done_;  // the last task of the job finished
  const std::function<void(int)>* job_ = nullptr;
  int job_size_ = 0;
  int next_task_ = 0;
  int unfinished_ = 0;
  long generation_ = 0;  // bumps once per job, so workers see each job once
  bool shutdown_ = false;
};

}  // namespace rewardc::rl
