// The control socket server alone: no client can lock the others out (idle and trickling
// connections, the connection cap, running out of descriptors, a dead client's burst).

#include "rigcal/acquire/control_server.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "support/daemon_process.h"
#include "rigcal/acquire/control_protocol.h"
#include "support/test_rig.h"

namespace rigcal {
namespace {

using nlohmann::json;
using test::ProtocolClient;

// An echo server on its own thread; the handler can be held to keep the loop busy.
struct EchoServer {
  test::ScratchDir dir{"ctlsrv"};
  std::atomic<int> handled{0};
  std::mutex hold_mutex;
  std::condition_variable hold_cv;
  bool hold = false;
  std::unique_ptr<ControlServer> server;
  std::thread loop;

  explicit EchoServer(ControlServerOptions options = {}) {
    server = std::make_unique<ControlServer>(
        (dir.path() / "s.sock").string(), options,
        [this](ClientId c, std::string_view line) {
          {
            std::unique_lock<std::mutex> lock(hold_mutex);
            hold_cv.wait(lock, [&] { return !hold; });
          }
          ++handled;
          server->send(c, to_line(ok_reply(nullptr, {{"echo", std::string(line)}})));
          if (line.find("listen") != std::string_view::npos) server->set_listening(c, true);
        },
        [](ClientId) {});
    loop = std::thread([this] { server->run(); });
  }
  ~EchoServer() {
    release();
    server->stop();
    loop.join();
  }
  void release() {
    std::lock_guard<std::mutex> lock(hold_mutex);
    hold = false;
    hold_cv.notify_all();
  }
  std::string path() const { return server->path(); }
};

double cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

TEST(ControlServer, SocketIsMode0660OfTheDaemonsGroup) {
  EchoServer s;
  struct stat st {};
  ASSERT_EQ(::lstat(s.path().c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 07777, 0660u);
  EXPECT_EQ(st.st_gid, ::getegid());
}

TEST(ControlServer, IdleAndTricklingClientsAreClosedListenersAreNot) {
  ControlServerOptions o;
  o.idle_timeout = std::chrono::milliseconds(300);
  EchoServer s(o);
  ProtocolClient idle, trickle, listener, busy;
  ASSERT_TRUE(idle.connect(s.path()));
  ASSERT_TRUE(trickle.connect(s.path()));
  ASSERT_TRUE(listener.connect(s.path()));
  ASSERT_TRUE(busy.connect(s.path()));
  ASSERT_TRUE(listener.request("listen"));  // not JSON: the echo server takes any line
  // The trickler sends a byte at a time and never completes its line; the busy one completes
  // a request every 100 ms.
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(900)) {
    trickle.send_raw("x");
    ASSERT_TRUE(busy.request("ping", 2000));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (ProtocolClient* c : {&idle, &trickle}) {
    auto reply = c->read_reply(2000);
    ASSERT_TRUE(reply);
    EXPECT_NE(reply->value("error", "").find("no complete request for 0.3 s"), std::string::npos) << reply->dump();
    EXPECT_FALSE(c->read_line(2000));
    EXPECT_TRUE(c->closed());
  }
  EXPECT_TRUE(listener.request("still here", 2000));
  EXPECT_TRUE(busy.request("still here", 2000));
}

TEST(ControlServer, SixtyFifthConnectionIsRefusedAndAFreedSlotIsReused) {
  EchoServer s;
  std::vector<std::unique_ptr<ProtocolClient>> clients;
  for (int k = 0; k < 64; ++k) {
    clients.push_back(std::make_unique<ProtocolClient>());
    ASSERT_TRUE(clients.back()->connect(s.path()));
    ASSERT_TRUE(clients.back()->request("hello", 5000)) << "client " << k;
  }
  ProtocolClient extra;
  ASSERT_TRUE(extra.connect(s.path()));  // the kernel accepts; the server refuses
  auto refusal = extra.read_reply(5000);
  ASSERT_TRUE(refusal);
  EXPECT_NE(refusal->value("error", "").find("too many clients (64)"), std::string::npos) << refusal->dump();
  EXPECT_FALSE(extra.read_line(2000));
  EXPECT_TRUE(extra.closed());
  clients.front()->close();
  for (int attempt = 0; attempt < 50; ++attempt) {  // the server notices the close on its next poll
    ProtocolClient again;
    ASSERT_TRUE(again.connect(s.path()));
    auto reply = again.request("back", 2000);
    ASSERT_TRUE(reply);
    if (reply->value("ok", false)) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL() << "a freed slot was never reused";
}

TEST(ControlServer, OutOfDescriptorsRefusesWithoutSpinning) {
  EchoServer s;
  ProtocolClient ok;
  ASSERT_TRUE(ok.connect(s.path()));
  ASSERT_TRUE(ok.request("before"));
  // Sockets made while descriptors remain, connected once none are left for the server.
  constexpr int kPending = 4;
  std::vector<int> fds;
  for (int k = 0; k < kPending; ++k) fds.push_back(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &old), 0);
  int highest = 0;
  for (int fd = 0; fd < 4096; ++fd)
    if (::fcntl(fd, F_GETFD) != -1) highest = fd;
  rlimit tight = old;
  tight.rlim_cur = static_cast<rlim_t>(highest + 1);
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &tight), 0);
  std::vector<int> fillers;  // the free numbers below the limit
  for (int fd; (fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC)) >= 0;) fillers.push_back(fd);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, s.path().c_str(), sizeof(addr.sun_path) - 1);
  for (int fd : fds) ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  const double cpu0 = cpu_seconds();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const double cpu = cpu_seconds() - cpu0;
  for (int fd : fillers) ::close(fd);
  ::setrlimit(RLIMIT_NOFILE, &old);
  std::printf("CPU over 1 s with %d connections pending and no descriptor left: %.3f s\n", kPending, cpu);
  // A loop that polls a listening socket it cannot accept from burns the whole second.
  EXPECT_LT(cpu, 0.5);
  int refused = 0;
  for (int fd : fds) {
    char buf[512] = {};
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 2000) == 1 && ::recv(fd, buf, sizeof buf - 1, 0) > 0 &&
        std::string(buf).find("out of file descriptors") != std::string::npos)
      ++refused;
    ::close(fd);
  }
  EXPECT_GE(refused, 1);
  EXPECT_TRUE(ok.request("after", 5000));
}

TEST(ControlServer, BurstFromAClientThatHungUpIsDropped) {
  EchoServer s;
  ProtocolClient blocker, dead;
  ASSERT_TRUE(blocker.connect(s.path()));
  ASSERT_TRUE(dead.connect(s.path()));
  ASSERT_TRUE(dead.request("first"));
  const int before = s.handled;
  {
    std::lock_guard<std::mutex> lock(s.hold_mutex);
    s.hold = true;
  }
  ASSERT_TRUE(blocker.send_raw("hold the loop\n"));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::string burst;
  for (int k = 0; k < 5000; ++k) burst += "{\"cmd\":\"list_sets\"}\n";
  ASSERT_TRUE(dead.send_raw(burst));
  dead.close();
  s.release();
  ASSERT_TRUE(blocker.read_reply(5000));
  // Only the blocker's line was handled after the hold; none of the 5000 of the gone client.
  ProtocolClient probe;
  ASSERT_TRUE(probe.connect(s.path()));
  ASSERT_TRUE(probe.request("probe"));
  EXPECT_EQ(s.handled - before, 2) << "handled lines of a client that had hung up";
  EXPECT_EQ(s.server->client_count(), 2u);
}

TEST(ControlServer, HalfClosedClientIsStillAnswered) {
  EchoServer s;
  ProtocolClient c;
  ASSERT_TRUE(c.connect(s.path()));
  ASSERT_TRUE(c.send_raw("one\ntwo\n"));
  ::shutdown(c.fd(), SHUT_WR);
  auto a = c.read_reply(5000);
  auto b = c.read_reply(5000);
  ASSERT_TRUE(a && b);
  EXPECT_EQ((*a)["echo"], "one");
  EXPECT_EQ((*b)["echo"], "two");
}

}  // namespace
}  // namespace rigcal
