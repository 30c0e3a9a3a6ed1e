#pragma once
// Client of rigcal-acquire's control socket (docs/protocol.md): a Unix stream socket carrying
// one JSON object per line. Everything runs on the client's own thread so the UI never waits on
// the daemon: requests are queued and answered through futures or callbacks, preview events go
// to an event handler, and a lost connection is retried until the daemon is back, re-sending the
// subscriptions registered with add_on_connect().

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace rigcal::app {

struct Reply {
  bool ok = false;
  std::string error;    // the daemon's reason, or why no answer came (not connected, lost)
  nlohmann::json body;  // the whole reply object
};

class ControlClient {
 public:
  using ReplyHandler = std::function<void(const Reply&)>;
  // `blob` is the lifted-out string member named by set_blob_member() (empty if none).
  using EventHandler = std::function<void(const nlohmann::json& event, std::string&& blob)>;

  explicit ControlClient(std::string socket_path);
  ~ControlClient();
  ControlClient(const ControlClient&) = delete;
  ControlClient& operator=(const ControlClient&) = delete;

  // Before start(). Handlers run on the client thread: keep them short.
  void set_event_handler(EventHandler handler);
  // Preview events carry ~0.5 MB of base64 in one string member; cutting it out of the line
  // before the JSON parser sees it (which would copy it character by character) is what keeps
  // four previews cheap. The member is left in the event as "".
  void set_blob_member(std::string member) { blob_member_ = std::move(member); }
  // Commands sent on every (re)connect, before anything queued, e.g. the preview subscription.
  void add_on_connect(nlohmann::json command, ReplyHandler on_reply = {});

  void start();
  void stop();

  // The command object gets an "id"; the handler runs once, on the client thread, with the
  // daemon's reply or with ok = false when not connected or the connection is lost meanwhile.
  void request(nlohmann::json command, ReplyHandler on_reply);
  std::future<Reply> request(nlohmann::json command);

  bool connected() const { return connected_; }
  int connects() const { return connects_; }  // successful connections so far
  std::string last_error() const;
  const std::string& socket_path() const { return path_; }

 private:
  struct Outgoing {
    std::uint64_t id;
    std::string line;
    ReplyHandler on_reply;
  };

  void run();
  bool try_connect();
  void disconnect(const std::string& why);
  void handle_line(std::string line);
  void wake();
  void set_error(std::string error);

  const std::string path_;
  EventHandler on_event_;
  std::string blob_member_;
  std::vector<std::pair<nlohmann::json, ReplyHandler>> on_connect_;

  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<bool> connected_{false};
  std::atomic<int> connects_{0};
  int wake_pipe_[2] = {-1, -1};
  int fd_ = -1;  // client thread only

  mutable std::mutex mutex_;  // guards queue_, next_id_, error_
  std::deque<Outgoing> queue_;
  std::uint64_t next_id_ = 1;
  std::string error_;

  // Client thread only.
  std::map<std::uint64_t, ReplyHandler> pending_;
  std::string inbuf_;
  std::string outbuf_;
};

}  // namespace rigcal::app
