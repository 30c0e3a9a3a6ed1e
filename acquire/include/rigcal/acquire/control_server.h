#pragma once
// The Unix-domain socket server behind the control protocol: one poll() loop, per-client input
// buffers with a line-length limit, per-client bounded output queues. Nothing a client does (send
// garbage, a huge line, never read) can block the loop or another client.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

namespace rigcal {

using ClientId = std::uint64_t;

struct ControlServerOptions {
  std::size_t max_line = 65536;            // longer request line: error reply, then close
  std::size_t droppable_limit = 2u << 20;  // droppable messages skipped above this backlog
  std::size_t hard_limit = 16u << 20;      // any message beyond this backlog closes the client
  int max_clients = 64;
  unsigned socket_mode = 0660;
  // A connection without a complete request for this long is closed (with an error line), so
  // that idle or trickling clients cannot hold the connection slots. Listeners (set_listening)
  // are exempt while they have no partial request pending.
  std::chrono::milliseconds idle_timeout{60000};
};

class ControlServer {
 public:
  // Called on the loop thread with one complete line (no '\n'); may call send() / close().
  using LineHandler = std::function<void(ClientId, std::string_view line)>;
  using DisconnectHandler = std::function<void(ClientId)>;

  // Binds and listens. Refuses (std::runtime_error) when another process answers on path; removes
  // a stale socket file otherwise. Creates the socket with options.socket_mode.
  ControlServer(std::string path, ControlServerOptions options, LineHandler on_line,
                DisconnectHandler on_disconnect);
  ~ControlServer();  // closes every client and removes the socket file
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  const std::string& path() const { return path_; }

  // Runs the loop until stop(). Call from one thread.
  void run();
  // From any thread (signal handlers excluded: use a thread that calls this).
  void stop();

  // Thread-safe. Queues one line ('\n' appended if missing). A droppable message (preview frame)
  // is skipped when the client's backlog exceeds droppable_limit; any message that would exceed
  // hard_limit closes the client. Returns false if the message was not queued.
  bool send(ClientId client, std::string line, bool droppable = false);

  // Thread-safe. Flushes what can be written without blocking, then closes.
  void close_after_flush(ClientId client);

  // Thread-safe. A listening client (subscribed to previews or events) waits for what the daemon
  // sends and need not send requests to stay connected.
  void set_listening(ClientId client, bool listening);

  std::size_t pending_bytes() const;  // queued, not yet written, over all clients

 private:
  struct Client {
    int fd = -1;
    std::string input;
    std::deque<std::string> output;
    std::size_t output_front_offset = 0;
    std::size_t backlog = 0;
    bool closing = false;  // close once output is flushed
    bool dead = false;     // close now
    bool listening = false;
    std::chrono::steady_clock::time_point last_request;  // or the connection, before the first
  };

  void wake();
  void accept_clients();
  void read_client(ClientId id);
  void write_client(Client& client);
  void reap();
  void expire_idle(std::chrono::steady_clock::time_point now);
  int poll_timeout_ms(std::chrono::steady_clock::time_point now) const;
  void shed_connection();

  std::string path_;
  ControlServerOptions options_;
  LineHandler on_line_;
  DisconnectHandler on_disconnect_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;   // eventfd
  int spare_fd_ = -1;  // given up to accept (and refuse) a connection when out of descriptors
  std::atomic<bool> stopping_{false};
  bool accept_paused_ = false;  // loop thread only
  mutable std::mutex mutex_;    // guards clients_ (the loop thread holds it only briefly)
  std::map<ClientId, Client> clients_;
  ClientId next_id_ = 1;
};

}  // namespace rigcal
