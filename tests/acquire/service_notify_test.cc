// The daemon under systemd's notify protocol, with a fake NOTIFY_SOCKET (a datagram socket this
// test binds, as systemd does): READY=1 once the control socket is bound, WATCHDOG=1 while the
// daemon makes progress, none while its control loop or a camera call is stalled (test hooks),
// pings again once it is released.

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rigcal/acquire/fake_camera.h"
#include "rigcal/acquire/service_notify.h"
#include "support/child_process.h"
#include "support/daemon_thread.h"
#include "support/fake_rig_file.h"

namespace rigcal {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// What systemd listens on: one datagram per sd_notify() call.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
      ADD_FAILURE() << "cannot bind " << path;
    }
  }
  ~NotifySocket() { ::close(fd_); }
  const std::string& path() const { return path_; }

  // The next message, or nothing within timeout.
  std::optional<std::string> receive(std::chrono::milliseconds timeout) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n < 0) return std::nullopt;
    return std::string(buf, static_cast<std::size_t>(n));
  }
  // Waits for a message that starts with `what`, skipping others, until timeout.
  bool wait_for(const std::string& what, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      const std::optional<std::string> m = receive(left);
      if (m && m->rfind(what, 0) == 0) return true;
    }
  }
  int count(const std::string& what, std::chrono::milliseconds during) {
    const auto deadline = std::chrono::steady_clock::now() + during;
    int n = 0;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return n;
      const std::optional<std::string> m = receive(left);
      if (m && m->rfind(what, 0) == 0) ++n;
    }
  }
  void drain() {
    while (receive(0ms)) {
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
};

// Blocks whoever calls hold() while engaged, until released.
class Stall {
 public:
  void hold() {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!engaged_) return;
    ++entered_;
    cv_.notify_all();
    cv_.wait(lock, [&] { return !engaged_; });
  }
  void engage() {
    std::lock_guard<std::mutex> lock(mutex_);
    engaged_ = true;
    entered_ = 0;
  }
  bool wait_entered(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return entered_ > 0; });
  }
  void release() {
    std::lock_guard<std::mutex> lock(mutex_);
    engaged_ = false;
    cv_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool engaged_ = false;
  int entered_ = 0;
};

// A fake camera whose trigger hangs while the stall is engaged, as a driver call that never returns.
class HangingCamera : public FakeCamera {
 public:
  HangingCamera(CameraConfig config, Stall& stall) : FakeCamera(std::move(config)), stall_(stall) {}
  void trigger(TriggerPurpose purpose) override {
    stall_.hold();
    FakeCamera::trigger(purpose);
  }

 private:
  Stall& stall_;
};

// systemd's environment for a service with WatchdogSec= (watchdog_usec 0: none asked for).
class ServiceEnvironment {
 public:
  ServiceEnvironment(const std::string& notify_socket, std::chrono::microseconds watchdog) {
    ::setenv("NOTIFY_SOCKET", notify_socket.c_str(), 1);
    ::unsetenv("WATCHDOG_PID");
    if (watchdog.count() > 0) {
      ::setenv("WATCHDOG_USEC", std::to_string(watchdog.count()).c_str(), 1);
    } else {
      ::unsetenv("WATCHDOG_USEC");
    }
  }
  ~ServiceEnvironment() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
  }
};

// Checks every 0.8 s, with 400 ms for the status reply: quick, and ample under sanitizers on a
// loaded host.
constexpr std::chrono::microseconds kWatchdog = 2400ms;
constexpr auto kCheckPeriod = 900ms;  // a third of kWatchdog, and some

struct Service {
  test::ScratchDir dir{"notify"};
  NotifySocket notify{(dir.path() / "notify").string()};
  Stall control_stall;
  Stall camera_stall;
  std::optional<ServiceEnvironment> env;  // read by every sd_notify(): kept until the watchdog is gone
  std::unique_ptr<ServiceWatchdog> watchdog;
  test::DaemonThread daemon;

  explicit Service(std::chrono::microseconds watchdog_interval = kWatchdog) {
    const test::FakeRigFile file = test::noise_rig_file(dir.path(), {"cam1", "cam2"});
    std::vector<std::unique_ptr<Camera>> cameras;
    for (const CameraConfig& c : file.rig.cameras)
      cameras.push_back(std::make_unique<HangingCamera>(c, camera_stall));
    DaemonOptions options;
    options.config_path = file.config();
    options.session_dir = file.session();
    options.before_request = [this] { control_stall.hold(); };
    daemon.start(options, std::move(cameras), [&](AcquisitionDaemon& d) {
      env.emplace(notify.path(), watchdog_interval);
      watchdog = std::make_unique<ServiceWatchdog>(d);
    });
  }
  ~Service() {
    control_stall.release();
    camera_stall.release();
    watchdog.reset();
    daemon.stop();
  }
};

TEST(ServiceWatchdogTest, ReadyOnceTheSocketIsUpThenPingsWhileTheDaemonMakesProgress) {
  Service service;
  const std::optional<std::string> first = service.notify.receive(5000ms);
  ASSERT_TRUE(first.has_value()) << "no READY=1";
  EXPECT_THAT(*first, StartsWith("READY=1"));
  EXPECT_THAT(*first, HasSubstr(service.daemon->socket_path()));
  // Ready means a client gets answers now.
  EXPECT_EQ(probe_control_socket(service.daemon->socket_path(), 5000ms), "");
  EXPECT_EQ(service.watchdog->interval(), kWatchdog);
  // A check every 0.8 s: 7 in 6 s, of which a loaded host under the sanitizers may lose most.
  EXPECT_GE(service.notify.count("WATCHDOG=1", 6000ms), 2);
  service.watchdog.reset();
  EXPECT_TRUE(service.notify.wait_for("STOPPING=1", 2000ms));
}

// Engages `stall` on a pinging service: no ping while it holds (`during` runs then), pings again
// once it is released.
void expect_no_pings_while_stalled(
    Service& service, Stall& stall, const std::string& what, const std::function<void()>& during = [] {}) {
  ASSERT_TRUE(service.notify.wait_for("WATCHDOG=1", 10000ms));
  stall.engage();
  ASSERT_TRUE(stall.wait_entered(5000ms)) << "the " << what << " never reached the stall";
  std::this_thread::sleep_for(kCheckPeriod);  // a check under way when the stall began may still ping
  service.notify.drain();
  during();
  EXPECT_EQ(service.notify.count("WATCHDOG=1", 2000ms), 0) << "pinged while the " << what << " was stalled";
  stall.release();
  EXPECT_TRUE(service.notify.wait_for("WATCHDOG=1", 10000ms)) << "no ping after the " << what << " went on";
}

TEST(ServiceWatchdogTest, NoPingsWhileTheControlLoopIsStalledAndPingsAgainAfter) {
  Service service;
  // The watchdog's own status request is what runs into the stall.
  expect_no_pings_while_stalled(service, service.control_stall, "control loop");
}

TEST(ServiceWatchdogTest, NoPingsWhileACameraCallHangsAndPingsAgainAfter) {
  Service service;
  // The preview pump triggers each camera for its board detection (2 Hz): it hangs in there,
  // holding the cameras; the control loop still answers status.
  expect_no_pings_while_stalled(service, service.camera_stall, "camera call", [&] {
    EXPECT_EQ(probe_control_socket(service.daemon->socket_path(), 5000ms), "");
  });
}

// 64 idle clients hold every connection slot: the probe is refused with an error line, which a
// running loop writes; crowding the daemon must not get it restarted.
TEST(ServiceWatchdogTest, PingsWhileClientsHoldEveryConnectionSlot) {
  Service service;
  ASSERT_TRUE(service.notify.wait_for("WATCHDOG=1", 10000ms));
  std::vector<int> clients;
  for (int i = 0; i < 64; ++i) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", service.daemon->socket_path().c_str());
    ASSERT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
    clients.push_back(fd);
  }
  std::this_thread::sleep_for(kCheckPeriod);
  service.notify.drain();
  EXPECT_GE(service.notify.count("WATCHDOG=1", 5000ms), 2);
  for (int fd : clients) ::close(fd);
}

TEST(ServiceWatchdogTest, ReadyButNoPingsWhenSystemdAsksForNoWatchdog) {
  Service service(std::chrono::microseconds(0));
  EXPECT_TRUE(service.notify.wait_for("READY=1", 5000ms));
  EXPECT_EQ(service.watchdog->interval().count(), 0);
  EXPECT_EQ(service.notify.count("WATCHDOG=1", 1000ms), 0);
}

// The binary as systemd runs it: main() wires the watchdog in.
TEST(RigcalAcquireServiceTest, TellsSystemdReadyPingsAndStopping) {
#if defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the binary's start-up doctor runs Aravis' discovery threads, which TSan cannot see into; "
                  "the in-process tests above cover the watchdog's threads";
#endif
  test::ScratchDir dir("notify-bin");
  NotifySocket notify((dir.path() / "notify").string());
  const test::FakeRigFile file = test::noise_rig_file(dir.path(), {"cam1", "cam2"});
  std::optional<test::ChildProcess> daemon;
  {
    const ServiceEnvironment env(notify.path(), kWatchdog);  // inherited by the child
    daemon.emplace(std::vector<std::string>{RIGCAL_ACQUIRE_BIN, "--config", file.config()},
                   (dir.path() / "acquire.log").string());
  }
  ASSERT_TRUE(daemon->started());
  EXPECT_TRUE(notify.wait_for("READY=1", 60000ms)) << daemon->log();
  EXPECT_EQ(probe_control_socket(file.socket(), 5000ms), "");
  EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 5000ms));
  daemon->signal(SIGTERM);
  EXPECT_TRUE(notify.wait_for("STOPPING=1", 30000ms));
  EXPECT_EQ(daemon->wait_for(30000ms), 0) << daemon->log();
}

TEST(ProbeControlSocketTest, NamesWhyThereIsNoAnswer) {
  test::ScratchDir dir("probe");
  EXPECT_THAT(probe_control_socket((dir.path() / "none.sock").string(), 200ms), HasSubstr("connect"));
  // A listening socket whose owner never accepts: the connection is queued, no reply comes.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string path = (dir.path() / "mute.sock").string();
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  EXPECT_THAT(probe_control_socket(path, 200ms), HasSubstr("no reply within 200 ms"));
  ::close(fd);
}

}  // namespace
}  // namespace rigcal
