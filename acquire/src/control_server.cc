#include "rigcal/acquire/control_server.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "rigcal/acquire/control_protocol.h"

namespace rigcal {

namespace {

std::system_error errno_error(const std::string& what) {
  return std::system_error(errno, std::generic_category(), what);
}

sockaddr_un socket_address(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    throw std::runtime_error("socket path \"" + path + "\" must be 1 to " +
                             std::to_string(sizeof(addr.sun_path) - 1) +
                             " bytes long (daemon.socket in the rig file)");
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

// True when a process accepts connections on path.
bool someone_listens(const sockaddr_un& addr) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const bool ok = ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

ControlServer::ControlServer(std::string path, ControlServerOptions options, LineHandler on_line,
                             DisconnectHandler on_disconnect)
    : path_(std::move(path)),
      options_(options),
      on_line_(std::move(on_line)),
      on_disconnect_(std::move(on_disconnect)) {
  const sockaddr_un addr = socket_address(path_);
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      throw std::runtime_error(path_ + " exists and is not a socket; remove it or change daemon.socket");
    }
    if (someone_listens(addr)) {
      throw std::runtime_error("another daemon already serves " + path_ +
                               "; stop it first (systemctl stop rigcal-acquire)");
    }
    ::unlink(path_.c_str());  // stale: its daemon died without cleaning up
  }
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) throw errno_error("socket()");
  // The socket file gets its mode from the umask at bind(); narrow it so that there is no moment
  // at which the world may connect.
  const mode_t old_mask = ::umask(0777 & ~static_cast<mode_t>(options_.socket_mode));
  const int bound = ::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
  const int bind_errno = errno;
  ::umask(old_mask);
  if (bound != 0) {
    ::close(listen_fd_);
    errno = bind_errno;
    throw errno_error("cannot create the control socket " + path_ +
                      " (does its directory exist and is it writable by this user?)");
  }
  ::chmod(path_.c_str(), static_cast<mode_t>(options_.socket_mode));
  if (::listen(listen_fd_, 16) != 0) {
    const int e = errno;
    ::close(listen_fd_);
    ::unlink(path_.c_str());
    errno = e;
    throw errno_error("listen() on " + path_);
  }
  spare_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake_fd_ < 0) {
    const int e = errno;
    ::close(listen_fd_);
    ::unlink(path_.c_str());
    errno = e;
    throw errno_error("eventfd()");
  }
}

ControlServer::~ControlServer() {
  for (auto& [id, client] : clients_) ::close(client.fd);
  clients_.clear();
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (wake_fd_ >= 0) ::close(wake_fd_);
  if (spare_fd_ >= 0) ::close(spare_fd_);
  ::unlink(path_.c_str());
}

void ControlServer::wake() {
  const std::uint64_t one = 1;
  [[maybe_unused]] ssize_t n = ::write(wake_fd_, &one, sizeof(one));
}

void ControlServer::stop() {
  stopping_ = true;
  wake();
}

std::size_t ControlServer::pending_bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t total = 0;
  for (const auto& [id, c] : clients_) total += c.dead ? 0 : c.backlog;
  return total;
}

bool ControlServer::send(ClientId id, std::string line, bool droppable) {
  if (line.empty() || line.back() != '\n') line += '\n';
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = clients_.find(id);
    if (it == clients_.end() || it->second.dead || it->second.closing) return false;
    Client& c = it->second;
    if (droppable && c.backlog > options_.droppable_limit) return false;
    if (c.backlog + line.size() > options_.hard_limit) {
      c.dead = true;  // it does not read: drop it rather than grow without bound
    } else {
      c.backlog += line.size();
      c.output.push_back(std::move(line));
    }
  }
  wake();
  return true;
}

void ControlServer::close_after_flush(ClientId id) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = clients_.find(id);
    if (it == clients_.end()) return;
    it->second.closing = true;
  }
  wake();
}

void ControlServer::set_listening(ClientId id, bool listening) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = clients_.find(id);
  if (it != clients_.end()) it->second.listening = listening;
}

// Out of descriptors, a pending connection keeps the listening socket readable and poll() would
// return at once forever: give up the spare descriptor to accept it, refuse it, take it back.
void ControlServer::shed_connection() {
  if (spare_fd_ >= 0) {
    ::close(spare_fd_);
    spare_fd_ = -1;
  }
  const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (fd >= 0) {
    const std::string line =
        to_line(error_reply(nullptr, "the daemon is out of file descriptors; retry later"));
    [[maybe_unused]] ssize_t n = ::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    ::close(fd);
  }
  spare_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
}

void ControlServer::accept_clients() {
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd < 0) {
      if (errno == EMFILE || errno == ENFILE) {
        shed_connection();
        if (spare_fd_ < 0) accept_paused_ = true;  // not even the spare back: stop polling for a while
      }
      return;  // EAGAIN or a transient error: try again at the next poll
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (static_cast<int>(clients_.size()) >= options_.max_clients) {
      const std::string line =
          to_line(error_reply(nullptr, "too many clients (" + std::to_string(options_.max_clients) +
                                           "); close another connection and retry"));
      [[maybe_unused]] ssize_t n = ::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      ::close(fd);
      continue;
    }
    Client c;
    c.fd = fd;
    c.last_request = std::chrono::steady_clock::now();
    clients_.emplace(next_id_++, std::move(c));
  }
}

void ControlServer::read_client(ClientId id) {
  // Only this (loop) thread touches fd and input and erases clients, so they are read unlocked.
  Client* client = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = clients_.find(id);
    if (it == clients_.end() || it->second.dead || it->second.closing) return;
    client = &it->second;
  }
  char buffer[65536];
  std::size_t budget =
      4 * sizeof(buffer);  // per poll round, so that one flooding client cannot starve others
  std::vector<std::string> lines;
  bool too_long = false;
  bool gone = false;
  bool finished = false;
  while (budget > 0) {
    const ssize_t n = ::recv(client->fd, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (n == 0) {
      finished = true;  // it sends no more; it may still read the replies
      break;
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) gone = true;
      break;
    }
    budget -= std::min(budget, static_cast<std::size_t>(n));
    std::size_t start = 0;
    for (ssize_t i = 0; i < n; ++i) {
      if (buffer[i] != '\n') continue;
      const std::size_t piece = static_cast<std::size_t>(i) - start;
      if (client->input.size() + piece > options_.max_line) {
        too_long = true;
        break;
      }
      client->input.append(buffer + start, piece);
      lines.push_back(std::move(client->input));
      client->input.clear();
      start = static_cast<std::size_t>(i) + 1;
    }
    if (too_long) break;
    client->input.append(buffer + start, static_cast<std::size_t>(n) - start);
    if (client->input.size() > options_.max_line) {
      too_long = true;
      break;
    }
  }
  if (!lines.empty()) client->last_request = std::chrono::steady_clock::now();
  for (auto& line : lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    {
      // A client dropped for not reading gets no more work done for it.
      std::lock_guard<std::mutex> lock(mutex_);
      if (client->dead) break;
    }
    on_line_(id, line);
  }
  if (too_long) {
    client->input.clear();
    client->input.shrink_to_fit();
    send(id, to_line(error_reply(nullptr, "request line longer than " + std::to_string(options_.max_line) +
                                              " bytes; connection closed")));
    close_after_flush(id);
  }
  if (gone) {
    std::lock_guard<std::mutex> lock(mutex_);
    client->dead = true;
  } else if (finished) {
    close_after_flush(id);
  }
}

void ControlServer::write_client(Client& c) {
  while (!c.output.empty()) {
    const std::string& front = c.output.front();
    const ssize_t n = ::send(c.fd, front.data() + c.output_front_offset, front.size() - c.output_front_offset,
                             MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) c.dead = true;
      return;
    }
    c.output_front_offset += static_cast<std::size_t>(n);
    c.backlog -= static_cast<std::size_t>(n);
    if (c.output_front_offset == front.size()) {
      c.output.pop_front();
      c.output_front_offset = 0;
    }
  }
}

void ControlServer::reap() {
  std::vector<ClientId> gone;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = clients_.begin(); it != clients_.end();) {
      Client& c = it->second;
      if (c.dead || (c.closing && c.output.empty())) {
        ::close(c.fd);
        gone.push_back(it->first);
        it = clients_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (ClientId id : gone) on_disconnect_(id);
}

void ControlServer::expire_idle(std::chrono::steady_clock::time_point now) {
  std::vector<ClientId> idle;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, c] : clients_) {
      if (c.dead || c.closing || (c.listening && c.input.empty())) continue;
      if (now - c.last_request >= options_.idle_timeout) idle.push_back(id);
    }
  }
  const auto seconds = std::chrono::duration<double>(options_.idle_timeout).count();
  for (ClientId id : idle) {
    std::ostringstream os;
    os << "no complete request for " << seconds << " s; connection closed";
    send(id, to_line(error_reply(nullptr, os.str())));
    close_after_flush(id);
  }
}

int ControlServer::poll_timeout_ms(std::chrono::steady_clock::time_point now) const {
  std::optional<std::chrono::steady_clock::time_point> next;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, c] : clients_) {
      if (c.dead || c.closing || (c.listening && c.input.empty())) continue;
      const auto due = c.last_request + options_.idle_timeout;
      if (!next || due < *next) next = due;
    }
  }
  int timeout = -1;
  if (next) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(*next - now).count();
    timeout = static_cast<int>(std::clamp<long long>(left, 0, 60'000));
  }
  if (accept_paused_) timeout = timeout < 0 ? 100 : std::min(timeout, 100);
  return timeout;
}

void ControlServer::run() {
  std::vector<pollfd> fds;
  std::vector<ClientId> ids;
  while (!stopping_) {
    fds.clear();
    ids.clear();
    if (accept_paused_ && spare_fd_ < 0) spare_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    accept_paused_ = spare_fd_ < 0;
    fds.push_back({listen_fd_, static_cast<short>(accept_paused_ ? 0 : POLLIN), 0});
    fds.push_back({wake_fd_, POLLIN, 0});
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto& [id, c] : clients_) {
        short events = 0;
        if (!c.closing) events |= POLLIN;
        if (!c.output.empty()) events |= POLLOUT;
        fds.push_back({c.fd, events, 0});
        ids.push_back(id);
      }
    }
    if (::poll(fds.data(), fds.size(), poll_timeout_ms(std::chrono::steady_clock::now())) < 0) {
      if (errno == EINTR) continue;
      throw errno_error("poll() on the control socket");
    }
    if (fds[1].revents & POLLIN) {
      std::uint64_t count = 0;
      [[maybe_unused]] ssize_t n = ::read(wake_fd_, &count, sizeof(count));
    }
    if (fds[0].revents & POLLIN) accept_clients();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const short rev = fds[k + 2].revents;
      if (rev & (POLLHUP | POLLERR)) {
        // The peer closed both directions: nobody will read a reply, so whatever it sent before
        // going (a burst of requests) is dropped unhandled. A half-close (shutdown of its
        // sending side, as `socat` does) is no hangup: its requests are still answered.
        std::lock_guard<std::mutex> lock(mutex_);
        if (auto it = clients_.find(ids[k]); it != clients_.end()) it->second.dead = true;
      } else if (rev & POLLIN) {
        read_client(ids[k]);
      }
    }
    expire_idle(std::chrono::steady_clock::now());
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto& [id, c] : clients_) {
        if (!c.dead && !c.output.empty()) write_client(c);
      }
    }
    reap();
  }
}

}  // namespace rigcal
