#include "rigcal/app/control_client.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace rigcal::app {
namespace {

constexpr int kRetryMs = 250;  // reconnect period while the daemon is away

void fail(const ControlClient::ReplyHandler& handler, const std::string& why) {
  if (!handler) return;
  Reply reply;
  reply.error = why;
  handler(reply);
}

}  // namespace

ControlClient::ControlClient(std::string socket_path) : path_(std::move(socket_path)) {
  if (::pipe2(wake_pipe_, O_NONBLOCK | O_CLOEXEC) != 0) {
    wake_pipe_[0] = wake_pipe_[1] = -1;
  }
}

ControlClient::~ControlClient() {
  stop();
  for (int fd : wake_pipe_) {
    if (fd >= 0) ::close(fd);
  }
}

void ControlClient::set_event_handler(EventHandler handler) { on_event_ = std::move(handler); }

void ControlClient::add_on_connect(nlohmann::json command, ReplyHandler on_reply) {
  on_connect_.emplace_back(std::move(command), std::move(on_reply));
}

void ControlClient::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void ControlClient::stop() {
  if (!running_.exchange(false)) return;
  wake();
  if (thread_.joinable()) thread_.join();
}

void ControlClient::request(nlohmann::json command, ReplyHandler on_reply) {
  if (!connected_) {
    fail(on_reply, "not connected to the daemon at " + path_);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t id = next_id_++;
    command["id"] = id;
    queue_.push_back({id, command.dump() + "\n", std::move(on_reply)});
  }
  wake();
}

std::future<Reply> ControlClient::request(nlohmann::json command) {
  auto promise = std::make_shared<std::promise<Reply>>();
  auto future = promise->get_future();
  request(std::move(command), [promise](const Reply& reply) { promise->set_value(reply); });
  return future;
}

std::string ControlClient::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void ControlClient::set_error(std::string error) {
  std::lock_guard<std::mutex> lock(mutex_);
  error_ = std::move(error);
}

void ControlClient::wake() {
  if (wake_pipe_[1] < 0) return;
  const char byte = 1;
  [[maybe_unused]] ssize_t n = ::write(wake_pipe_[1], &byte, 1);
}

bool ControlClient::try_connect() {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path)) {
    set_error("socket path too long: " + path_);
    return false;
  }
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    set_error(std::string("socket(): ") + std::strerror(errno));
    return false;
  }
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    set_error("cannot connect to " + path_ + ": " + std::strerror(errno));
    ::close(fd);
    return false;
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  fd_ = fd;
  inbuf_.clear();
  outbuf_.clear();
  set_error("");
  // Subscriptions go out first so that the daemon's state after a restart matches ours.
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [command, handler] : on_connect_) {
    nlohmann::json c = command;
    const std::uint64_t id = next_id_++;
    c["id"] = id;
    outbuf_ += c.dump() + "\n";
    pending_[id] = handler;
  }
  connected_ = true;
  ++connects_;
  return true;
}

void ControlClient::disconnect(const std::string& why) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  connected_ = false;
  set_error(why);
  auto pending = std::move(pending_);
  pending_.clear();
  std::deque<Outgoing> queued;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queued.swap(queue_);
  }
  for (auto& [id, handler] : pending) fail(handler, why);
  for (auto& out : queued) fail(out.on_reply, why);
}

void ControlClient::handle_line(std::string line) {
  if (line.empty()) return;
  std::string blob;
  if (!blob_member_.empty()) {
    const std::string key = "\"" + blob_member_ + "\":\"";
    const std::size_t at = line.find(key);
    if (at != std::string::npos) {
      const std::size_t begin = at + key.size();
      const std::size_t end = line.find('"', begin);
      if (end != std::string::npos && line.find('\\', begin) > end) {
        blob.assign(line, begin, end - begin);
        line.erase(begin, end - begin);
      }
    }
  }
  nlohmann::json message = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (message.is_discarded() || !message.is_object()) return;  // not ours to crash on
  const auto id_it = message.find("id");
  if (id_it != message.end() && id_it->is_number_unsigned() && !message.contains("event")) {
    const auto it = pending_.find(id_it->get<std::uint64_t>());
    if (it == pending_.end()) return;
    ReplyHandler handler = std::move(it->second);
    pending_.erase(it);
    if (!handler) return;
    Reply reply;
    reply.ok = message.value("ok", false);
    if (!reply.ok) {
      const auto err = message.find("error");
      if (err != message.end()) {
        reply.error = err->is_string() ? err->get<std::string>() : err->dump();
      } else {
        reply.error = "refused";
      }
    }
    reply.body = std::move(message);
    handler(reply);
    return;
  }
  if (on_event_) on_event_(message, std::move(blob));
}

void ControlClient::run() {
  using Clock = std::chrono::steady_clock;
  auto next_attempt = Clock::now();
  char buffer[65536];
  while (running_) {
    if (fd_ < 0) {
      if (Clock::now() >= next_attempt) {
        if (!try_connect()) next_attempt = Clock::now() + std::chrono::milliseconds(kRetryMs);
      }
      if (fd_ < 0) {
        pollfd wake_fd{wake_pipe_[0], POLLIN, 0};
        ::poll(&wake_fd, 1, kRetryMs);
        while (::read(wake_pipe_[0], buffer, sizeof(buffer)) > 0) {
        }
        // Anything queued while down was refused at request(); drop races here.
        std::deque<Outgoing> queued;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          queued.swap(queue_);
        }
        for (auto& out : queued) fail(out.on_reply, "not connected to the daemon at " + path_);
        continue;
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      while (!queue_.empty()) {
        Outgoing out = std::move(queue_.front());
        queue_.pop_front();
        outbuf_ += out.line;
        pending_[out.id] = std::move(out.on_reply);
      }
    }
    pollfd fds[2] = {{fd_, static_cast<short>(POLLIN | (outbuf_.empty() ? 0 : POLLOUT)), 0},
                     {wake_pipe_[0], POLLIN, 0}};
    if (::poll(fds, 2, 500) < 0) {
      if (errno == EINTR) continue;
      disconnect(std::string("poll(): ") + std::strerror(errno));
      continue;
    }
    if (fds[1].revents & POLLIN) {
      while (::read(wake_pipe_[0], buffer, sizeof(buffer)) > 0) {
      }
    }
    if (fds[0].revents & POLLOUT) {
      const ssize_t n = ::send(fd_, outbuf_.data(), outbuf_.size(), MSG_NOSIGNAL);
      if (n > 0) {
        outbuf_.erase(0, static_cast<std::size_t>(n));
      } else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
        disconnect(std::string("connection lost: ") + std::strerror(errno));
        continue;
      }
    }
    if (fds[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      bool closed = false;
      for (;;) {
        const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
        if (n > 0) {
          inbuf_.append(buffer, static_cast<std::size_t>(n));
          continue;
        }
        if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) closed = true;
        break;
      }
      std::size_t start = 0;
      for (std::size_t nl; (nl = inbuf_.find('\n', start)) != std::string::npos; start = nl + 1) {
        handle_line(inbuf_.substr(start, nl - start));
      }
      inbuf_.erase(0, start);
      if (closed) {
        disconnect("the daemon closed the connection");
        next_attempt = Clock::now() + std::chrono::milliseconds(kRetryMs);
      }
    }
  }
  if (fd_ >= 0) disconnect("client stopped");
}

}  // namespace rigcal::app
