#pragma once
// An AcquisitionDaemon in this process, served on a thread of its own, over cameras the test
// made (fake ones it holds to show frames or inject faults); stopped and joined when it goes.

#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "rigcal/acquire/acquisition_daemon.h"
#include "rigcal/acquire/fake_camera.h"
#include "rigcal/calib/formats/rig_config.h"
#include "support/third_party_threads.h"

namespace rigcal::test {

// A FakeCamera for each camera of the rig, in its order; `fakes` gets a pointer to each.
inline std::vector<std::unique_ptr<Camera>> fake_cameras(const RigConfig& rig,
                                                         std::vector<FakeCamera*>* fakes) {
  std::vector<std::unique_ptr<Camera>> cams;
  fakes->clear();
  for (const CameraConfig& c : rig.cameras) {
    auto cam = std::make_unique<FakeCamera>(c);
    fakes->push_back(cam.get());
    cams.push_back(std::move(cam));
  }
  return cams;
}

class DaemonThread {
 public:
  DaemonThread() = default;
  ~DaemonThread() { stop(); }
  DaemonThread(const DaemonThread&) = delete;
  DaemonThread& operator=(const DaemonThread&) = delete;

  // `before_run` sees the daemon made, before its loop starts (to attach a watchdog, say).
  void start(const DaemonOptions& options, std::vector<std::unique_ptr<Camera>> cameras,
             const std::function<void(AcquisitionDaemon&)>& before_run = {}) {
    stop();
    daemon_ = std::make_unique<AcquisitionDaemon>(options, std::move(cameras));
    if (before_run) before_run(*daemon_);
    loop_ = std::thread([this] { daemon_->run(); });
  }
  // Stops and destroys the daemon (releasing its session); start() may follow.
  void stop() {
    if (!daemon_) return;
    daemon_->request_stop();
    loop_.join();
    daemon_.reset();
  }
  AcquisitionDaemon* operator->() const { return daemon_.get(); }
  AcquisitionDaemon& operator*() const { return *daemon_; }

 private:
  std::unique_ptr<AcquisitionDaemon> daemon_;
  std::thread loop_;
};

}  // namespace rigcal::test
