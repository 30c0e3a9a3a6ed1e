#pragma once
// Work handed to the UI thread by the client and worker threads: a reply arrives on the client
// thread, its effect on what is shown runs at the start of the next UI frame.

#include <functional>
#include <mutex>
#include <vector>

namespace rigcal::app {

class UiQueue {
 public:
  void post(std::function<void()> task) {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks_.push_back(std::move(task));
  }
  // UI thread.
  void run_pending() {
    std::vector<std::function<void()>> tasks;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      tasks.swap(tasks_);
    }
    for (auto& task : tasks) task();
  }

 private:
  std::mutex mutex_;
  std::vector<std::function<void()>> tasks_;
};

}  // namespace rigcal::app
