#include "base/thread_pool.h"

#include <algorithm>
#include <utility>

namespace rewardc::base {

ThreadPool::ThreadPool(int num_threads, std::function<void()> thread_init)
    : num_threads_(std::max(1, num_threads)) {
  workers_.reserve(num_threads_ - 1);
  for (int w = 1; w < num_threads_; ++w) {
    workers_.emplace_back([this, w, thread_init] {
      if (thread_init) thread_init();
      WorkerLoop(w);
    });
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::Chunk(int n, int part, int* begin, int* end) const {
  // Near-equal contiguous chunks; the first n % parts chunks get one extra.
  const int base = n / num_threads_;
  const int extra = n % num_threads_;
  *begin = part * base + std::min(part, extra);
  *end = *begin + base + (part < extra ? 1 : 0);
}

void ThreadPool::ParallelFor(int n, const std::function<void(int, int)>& fn) {
  if (n <= 0) return;
  if (workers_.empty()) {
    fn(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &fn;
    job_n_ = n;
    pending_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  work_ready_.notify_all();

  // the caller takes part 0
  int begin = 0;
  int end = 0;
  Chunk(n, 0, &begin, &end);
  if (begin < end) fn(begin, end);

  std::unique_lock<std::mutex> lock(mutex_);
  work_done_.wait(lock, [this] { return pending_ == 0; });
  job_ = nullptr;
}

void ThreadPool::WorkerLoop(int worker) {
  long seen = 0;
  while (true) {
    const std::function<void(int, int)>* job = nullptr;
    int n = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_ready_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
      job = job_;
      n = job_n_;
    }
    int begin = 0;
    int end = 0;
    Chunk(n, worker, &begin, &end);
    if (begin < end) (*job)(begin, end);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) work_done_.notify_one();
    }
  }
}

}  // namespace rewardc::base
