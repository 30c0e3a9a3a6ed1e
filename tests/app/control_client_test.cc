// ControlClient against a scripted daemon stand-in on a real Unix socket: replies matched by id
// out of order, events routed to the handler, the on-connect subscription re-sent after the
// "daemon" restarts, and requests failing (not hanging) while it is away.

#include "rigcal/app/control_client.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace {

using nlohmann::json;
using rigcal::app::ControlClient;
using rigcal::app::Reply;

// Accepts one connection at a time; answers every request line, the later-numbered first when
// two arrive together, and sends an event after each reply.
class FakeDaemon {
 public:
  explicit FakeDaemon(std::string path) : path_(std::move(path)) {
    ::unlink(path_.c_str());
    listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path_.c_str());
    EXPECT_EQ(::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    EXPECT_EQ(::listen(listen_fd_, 4), 0);
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeDaemon() {
    ::shutdown(listen_fd_, SHUT_RDWR);
    ::close(listen_fd_);
    if (conn_fd_ >= 0) ::shutdown(conn_fd_, SHUT_RDWR);
    thread_.join();
    ::unlink(path_.c_str());
  }
  std::vector<std::string> commands() {
    std::lock_guard<std::mutex> lock(mutex_);
    return commands_;
  }

 private:
  void serve() {
    conn_fd_ = ::accept(listen_fd_, nullptr, nullptr);
    if (conn_fd_ < 0) return;
    std::string buf;
    char chunk[4096];
    for (;;) {
      const ssize_t n = ::recv(conn_fd_, chunk, sizeof(chunk), 0);
      if (n <= 0) break;
      buf.append(chunk, static_cast<std::size_t>(n));
      std::vector<json> batch;
      for (std::size_t nl; (nl = buf.find('\n')) != std::string::npos; buf.erase(0, nl + 1)) {
        batch.push_back(json::parse(buf.substr(0, nl)));
      }
      std::string out;
      for (auto it = batch.rbegin(); it != batch.rend(); ++it) {
        const std::string cmd = (*it)["cmd"];
        {
          std::lock_guard<std::mutex> lock(mutex_);
          commands_.push_back(cmd);
        }
        json reply = cmd == "bad" ? json{{"id", (*it)["id"]}, {"ok", false}, {"error", "refused: no"}}
                                  : json{{"id", (*it)["id"]}, {"ok", true}, {"echo", cmd}};
        out += reply.dump() + "\n" +
               json{{"event", "sets"}, {"action", "added"}, {"data", "Zm9vYmFy"}}.dump() + "\n";
      }
      if (::send(conn_fd_, out.data(), out.size(), MSG_NOSIGNAL) < 0) break;
    }
    ::close(conn_fd_);
    conn_fd_ = -1;
  }

  std::string path_;
  int listen_fd_ = -1;
  std::atomic<int> conn_fd_{-1};
  std::thread thread_;
  std::mutex mutex_;
  std::vector<std::string> commands_;
};

template <typename F>
bool eventually(F&& condition) {
  for (int i = 0; i < 400; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

std::string socket_path() {
  return (std::filesystem::temp_directory_path() / ("rigcal_cc_" + std::to_string(::getpid()) + ".sock"))
      .string();
}

TEST(ControlClient, MatchesRepliesByIdAndRoutesEvents) {
  const std::string path = socket_path();
  FakeDaemon daemon(path);
  ControlClient client(path);
  std::atomic<int> events{0};
  client.set_blob_member("data");
  client.set_event_handler([&](const json& e, std::string&& blob) {
    // The big member arrives lifted out of the event, which keeps it as "".
    if (e.value("event", "") == "sets" && blob == "Zm9vYmFy" && e.value("data", "?").empty()) ++events;
  });
  client.start();
  ASSERT_TRUE(eventually([&] { return client.connected(); }));
  auto a = client.request(json{{"cmd", "status"}});
  auto b = client.request(json{{"cmd", "list_sets"}});
  auto c = client.request(json{{"cmd", "bad"}});
  const Reply ra = a.get();
  const Reply rb = b.get();
  const Reply rc = c.get();
  EXPECT_TRUE(ra.ok);
  EXPECT_EQ(ra.body["echo"], "status");
  EXPECT_EQ(rb.body["echo"], "list_sets");
  EXPECT_FALSE(rc.ok);
  EXPECT_EQ(rc.error, "refused: no");
  EXPECT_TRUE(eventually([&] { return events == 3; }));
}

TEST(ControlClient, FailsRequestsWhileAwayAndResubscribesAfterRestart) {
  const std::string path = socket_path();
  ControlClient client(path);
  client.add_on_connect(json{{"cmd", "preview"}, {"max_fps", 5}});
  client.start();
  const Reply away = client.request(json{{"cmd", "status"}}).get();
  EXPECT_FALSE(away.ok);
  EXPECT_NE(away.error.find("not connected"), std::string::npos) << away.error;
  {
    FakeDaemon first(path);
    ASSERT_TRUE(eventually([&] { return client.connected(); }));
    EXPECT_TRUE(eventually([&] { return first.commands() == std::vector<std::string>{"preview"}; }));
  }
  EXPECT_TRUE(eventually([&] { return !client.connected(); }));
  FakeDaemon second(path);
  ASSERT_TRUE(eventually([&] { return client.connected(); }));
  EXPECT_EQ(client.connects(), 2);
  EXPECT_TRUE(eventually([&] { return second.commands() == std::vector<std::string>{"preview"}; }));
  EXPECT_TRUE(client.request(json{{"cmd", "status"}}).get().ok);
}

}  // namespace
