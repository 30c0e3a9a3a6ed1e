// The control socket server alone: no client can lock the others out (idle and trickling
// connections, the connection cap, running out of descriptors, a dead client's burst).

#include "rigcal/acquire/control_server.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "rigcal/acquire/control_protocol.h"
#include "support/protocol_client.h"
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
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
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
    EXPECT_NE(reply->value("error", "").find("no complete request for 0.3 s"), std::string::npos)
        << reply->dump();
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
  // Three slots: the blocker, the probe and one more fit only once the dead client's is free.
  ControlServerOptions options;
  options.max_clients = 3;
  EchoServer s(options);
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
  ProtocolClient third;
  ASSERT_TRUE(third.connect(s.path()));
  const auto reply = third.request("third", 5000);
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)["ok"], true) << "the hung-up client still holds its connection slot: " << reply->dump();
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

TEST(ControlServer, LinesAreFramedAcrossPartialWrites) {
  EchoServer s;
  ProtocolClient c;
  ASSERT_TRUE(c.connect(s.path()));
  // One line in three writes, then two lines and a blank one in one write, a CRLF line, and a
  // line whose newline comes in a write of its own.
  for (const char* piece : {"fi", "r", "st\nsecond\n\nthird\r\nfou", "rth", "\n"}) {
    ASSERT_TRUE(c.send_raw(piece));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (const char* expected : {"first", "second", "third", "fourth"}) {
    const auto reply = c.read_reply(5000);
    ASSERT_TRUE(reply) << "no reply for " << expected;
    EXPECT_EQ((*reply)["echo"], expected);
  }
  EXPECT_FALSE(c.read_reply(200)) << "a blank line was handled";
  EXPECT_EQ(s.handled, 4);
}

TEST(ControlServer, OverLongLineGetsTheErrorReplyAndIsClosed) {
  ControlServerOptions options;
  options.max_line = 100;
  EchoServer s(options);
  ProtocolClient exact, longer, unfinished;
  ASSERT_TRUE(exact.connect(s.path()));
  ASSERT_TRUE(longer.connect(s.path()));
  ASSERT_TRUE(unfinished.connect(s.path()));
  // max_line bytes are a request; one more is not, whether or not its newline has arrived.
  const auto reply = exact.request(std::string(100 - 2, 'x'));  // the dump adds two quotes
  ASSERT_TRUE(reply);
  EXPECT_EQ((*reply)["ok"], true);
  for (ProtocolClient* c : {&longer, &unfinished}) {
    ASSERT_TRUE(c->send_raw("short\n" + std::string(101, 'y') + (c == &longer ? "\n" : "")));
    const auto first = c->read_reply(5000);
    ASSERT_TRUE(first);
    EXPECT_EQ((*first)["echo"], "short") << "the line before the long one is handled";
    const auto error = c->read_reply(5000);
    ASSERT_TRUE(error);
    EXPECT_EQ((*error)["ok"], false);
    EXPECT_TRUE((*error)["id"].is_null());
    EXPECT_EQ((*error)["error"], "request line longer than 100 bytes; connection closed");
    EXPECT_FALSE(c->read_line(5000));
    EXPECT_TRUE(c->closed());
  }
  EXPECT_EQ(s.handled, 3);
}

TEST(ControlServer, ClientThatStopsReadingIsDroppedWithoutStallingTheOthers) {
  ControlServerOptions options;
  options.hard_limit = 256u << 10;
  EchoServer s(options);
  ProtocolClient deaf, other;
  ASSERT_TRUE(deaf.connect(s.path()));
  ASSERT_TRUE(other.connect(s.path()));
  // 8 MB of requests whose echoes the deaf client never reads: far more than the socket buffers
  // and the hard limit hold. Sending stops when the server has closed the connection.
  const std::string line = "{\"pad\":\"" + std::string(1000, 'p') + "\"}\n";
  std::string chunk;
  for (int k = 0; k < 64; ++k) chunk += line;
  std::thread flood([&] {
    for (int k = 0; k < 128 && deaf.send_raw(chunk); ++k) {
    }
  });
  // Meanwhile the other client is answered at once, request after request.
  for (int k = 0; k < 20; ++k) {
    const auto reply = other.request("ping " + std::to_string(k), 5000);
    ASSERT_TRUE(reply) << "request " << k << " of the other client was not answered";
    EXPECT_EQ((*reply)["echo"], "\"ping " + std::to_string(k) + "\"");
  }
  flood.join();
  // The deaf client's connection was closed: after what was queued before, the stream ends.
  while (deaf.read_line(5000)) {
  }
  EXPECT_TRUE(deaf.closed()) << "the client that stopped reading is still connected";
  EXPECT_LT(s.handled, 128 * 64) << "every request of the dropped client was handled";
}

TEST(ControlServer, ManyClientsInterleavedEachGetTheirRepliesInOrder) {
  EchoServer s;
  constexpr int kClients = 40;
  constexpr int kRequests = 25;
  std::vector<std::unique_ptr<ProtocolClient>> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.push_back(std::make_unique<ProtocolClient>());
    ASSERT_TRUE(clients.back()->connect(s.path()));
  }
  for (int k = 0; k < kRequests; ++k) {
    for (int c = 0; c < kClients; ++c) {
      ASSERT_TRUE(
          clients[static_cast<std::size_t>(c)]->send_raw(std::to_string(c) + ":" + std::to_string(k) + "\n"));
    }
  }
  for (int c = 0; c < kClients; ++c) {
    for (int k = 0; k < kRequests; ++k) {
      const auto reply = clients[static_cast<std::size_t>(c)]->read_reply(5000);
      ASSERT_TRUE(reply) << "client " << c << " request " << k;
      EXPECT_EQ((*reply)["echo"], std::to_string(c) + ":" + std::to_string(k));
    }
  }
  EXPECT_EQ(s.handled, kClients * kRequests);
}

}  // namespace
}  // namespace rigcal
