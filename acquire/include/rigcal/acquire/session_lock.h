#pragma once
// One daemon per session: an exclusive flock on SESSION/daemon.lock, held for the lifetime of the
// object (the kernel drops it when the process dies, however it dies). The file records the
// holder's pid for the refusal message.

#include <string>

namespace rigcal {

class SessionLock {
 public:
  // Creates the session directory if needed. Throws std::runtime_error naming the session and
  // the pid of the daemon that holds it.
  explicit SessionLock(const std::string& session_dir);
  ~SessionLock();
  SessionLock(const SessionLock&) = delete;
  SessionLock& operator=(const SessionLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace rigcal
