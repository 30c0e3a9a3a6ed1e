#pragma once
// A fixed set of threads that run batches of jobs: the daemon's board check of the frames of a
// set, one job a frame. Threads that live as long as the daemon, not one started per job
// (std::async): OpenCV keeps the thread-local data of every thread that ran one of its parallel
// loops (~0.8 kB) after the thread has ended, a leak of 3 kB a set of four cameras. And not
// cv::parallel_for_: OpenCV runs a parallel loop started while another one runs anywhere in the
// process (the preview detector's) serially, one frame after the other.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rigcal {

class WorkerPool {
 public:
  explicit WorkerPool(std::size_t threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Runs job(0), ..., job(n - 1) on the pool's threads and returns when all have; rethrows the
  // first exception a job threw. One batch at a time: callers from several threads take turns.
  void run(std::size_t n, const std::function<void(std::size_t)>& job);

 private:
  void work();

  std::mutex mutex_;
  std::condition_variable work_cv_;  // a job is there, or stopping
  std::condition_variable done_cv_;  // the batch is done, or the pool is free for the next
  const std::function<void(std::size_t)>* job_ = nullptr;
  std::size_t next_ = 0, count_ = 0, done_ = 0;
  std::exception_ptr error_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace rigcal
