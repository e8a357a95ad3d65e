#include "base/thread_pool.h"

#include <algorithm>
#include <utility>

namespace rewardc::base {

ThreadPool::ThreadPool(int num_threads, std::function<void()> thread_init)
    : num_threads_(std::max(1, num_threads)) {
  workers_.reserve(num_threads_ - 1);
  for (int w = 1; w < num_threads_; ++w) {
    workers_.emplace_back([this, thread_init] {
      if (thread_init) thread_init();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++started_;
      }
      work_done_.notify_one();
      WorkerLoop();
    });
  }
  // every worker has run its init before the first job can start
  std::unique_lock<std::mutex> lock(mutex_);
  work_done_.wait(lock, [this] { return started_ == static_cast<int>(workers_.size()); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& t : workers_) t.join();
}

int ThreadPool::NumBlocks(int n) const {
  return std::max(0, std::min(n, kBlocksPerThread * num_threads_));
}

void ThreadPool::Block(int n, int b, int* begin, int* end) const {
  const int blocks = NumBlocks(n);
  const int base = n / blocks;
  const int extra = n % blocks;
  *begin = b * base + std::min(b, extra);
  *end = *begin + base + (b < extra ? 1 : 0);
}

void ThreadPool::RunBlocks(const std::function<void(int, int)>& fn, int n, int blocks) {
  for (int b = next_block_.fetch_add(1, std::memory_order_relaxed); b < blocks;
       b = next_block_.fetch_add(1, std::memory_order_relaxed)) {
    int begin = 0;
    int end = 0;
    Block(n, b, &begin, &end);
    fn(begin, end);
  }
}

void ThreadPool::ParallelFor(int n, const std::function<void(int, int)>& fn) {
  if (n <= 0) return;
  if (workers_.empty()) {
    fn(0, n);
    return;
  }
  const int blocks = NumBlocks(n);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &fn;
    job_n_ = n;
    job_blocks_ = blocks;
    next_block_.store(0, std::memory_order_relaxed);
    job_open_ = true;
    ++generation_;
  }
  work_ready_.notify_all();
  RunBlocks(fn, n, blocks);

  // Every block is taken. Close the job, so that workers waking from now on
  // leave it alone, and wait only for those still running a block: their
  // writes are visible here once they have said so under the mutex.
  std::unique_lock<std::mutex> lock(mutex_);
  job_open_ = false;
  work_done_.wait(lock, [this] { return active_ == 0; });
  job_ = nullptr;
}

void ThreadPool::WorkerLoop() {
  long seen = 0;
  while (true) {
    const std::function<void(int, int)>* job = nullptr;
    int n = 0;
    int blocks = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_ready_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
      if (!job_open_) continue;  // woke too late: the caller did this job
      job = job_;
      n = job_n_;
      blocks = job_blocks_;
      ++active_;
    }
    RunBlocks(*job, n, blocks);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--active_ == 0) work_done_.notify_one();
    }
  }
}

}  // namespace rewardc::base
