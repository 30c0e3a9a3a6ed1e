#include "rigcal/acquire/worker_pool.h"

#include <algorithm>

namespace rigcal {

WorkerPool::WorkerPool(std::size_t threads) {
  for (std::size_t k = 0; k < std::max<std::size_t>(1, threads); ++k) threads_.emplace_back([this] { work(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkerPool::run(std::size_t n, const std::function<void(std::size_t)>& job) {
  if (n == 0) return;
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [&] { return job_ == nullptr; });
  job_ = &job;
  next_ = 0;
  count_ = n;
  done_ = 0;
  error_ = nullptr;
  work_cv_.notify_all();
  done_cv_.wait(lock, [&] { return done_ == count_; });
  job_ = nullptr;
  const std::exception_ptr error = error_;
  done_cv_.notify_all();
  lock.unlock();
  if (error) std::rethrow_exception(error);
}

void WorkerPool::work() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    work_cv_.wait(lock, [&] { return stopping_ || (job_ != nullptr && next_ < count_); });
    if (stopping_) return;
    const std::size_t k = next_++;
    const auto* job = job_;
    lock.unlock();
    std::exception_ptr error;
    try {
      (*job)(k);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    if (error && !error_) error_ = error;
    if (++done_ == count_) done_cv_.notify_all();
  }
}

}  // namespace rigcal
