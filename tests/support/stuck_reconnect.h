#pragma once
// Keeps a fake camera's reconnect attempts stuck inside the camera (FakeCamera::hold_reconnects)
// for the life of this object, but at most `limit`: then lets them go, so that code that wrongly
// waits for the attempt makes its test fail (still_held() turns false) instead of hanging it.

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "rigcal/acquire/fake_camera.h"

namespace rigcal::test {

class StuckReconnect {
 public:
  StuckReconnect(FakeCamera& camera, std::chrono::milliseconds limit) : camera_(camera) {
    camera_.hold_reconnects(true);
    watchdog_ = std::thread([this, limit] {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, limit, [&] { return done_; });
      camera_.hold_reconnects(false);
      released_ = true;
    });
  }
  ~StuckReconnect() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    watchdog_.join();
  }
  StuckReconnect(const StuckReconnect&) = delete;
  StuckReconnect& operator=(const StuckReconnect&) = delete;

  // An attempt is waiting inside the camera (waits up to timeout for one to arrive).
  bool attempt_held(std::chrono::milliseconds timeout) const { return camera_.wait_reconnect_held(timeout); }
  // The attempt has been stuck all along: the limit has not let it go.
  bool still_held() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return !released_ && camera_.wait_reconnect_held(std::chrono::milliseconds(0));
  }

 private:
  FakeCamera& camera_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  bool released_ = false;
  std::thread watchdog_;
};

}  // namespace rigcal::test
