#pragma once
// Child processes of a test: a program run to completion with its output captured, and a
// long-running one (a daemon, the GUI under xvfb-run) that is reaped, or killed, when the test
// ends whatever it asserted.

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace rigcal::test {

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The exit code, or 128 + the signal that ended it.
inline int exit_code(int wait_status) {
  return WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : 128 + WTERMSIG(wait_status);
}

struct RunResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs a program to completion, capturing stdout and stderr.
inline RunResult run_program(const std::vector<std::string>& args, const std::string& scratch) {
  static int counter = 0;
  const std::string out_path =
      scratch + "/run-" + std::to_string(::getpid()) + "-" + std::to_string(counter) + ".out";
  const std::string err_path =
      scratch + "/run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  RunResult r;
  r.code = exit_code(status);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  ::unlink(out_path.c_str());
  ::unlink(err_path.c_str());
  return r;
}

struct ChildOptions {
  std::vector<std::string> extra_env = {};  // NAME=value, added to this process's environment
  // Its own process group, signalled as a whole: what it starts goes with it (xvfb-run's Xvfb).
  bool own_group = false;
};

// A program running beside the test (found on PATH unless the name has a '/'), its stdout and
// stderr in `log`. SIGTERM, then SIGKILL, if it is still running when the object goes.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& args, const std::string& log, const ChildOptions& options = {})
      : log_(log), own_group_(options.own_group) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::vector<std::string> env_strings;
    for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
    for (const std::string& e : options.extra_env) env_strings.push_back(e);
    std::vector<char*> envp;
    for (std::string& e : env_strings) envp.push_back(e.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    if (own_group_) {
      posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
      posix_spawnattr_setpgroup(&attr, 0);
    }
    if (posix_spawnp(&pid_, argv[0], &fa, &attr, argv.data(), envp.data()) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
  }
  ~ChildProcess() {
    if (running()) terminate(std::chrono::seconds(10));
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_; }
  std::string log() const { return slurp(log_); }

  bool running() {
    if (pid_ <= 0 || status_) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) status_ = exit_code(st);
    return !status_;
  }
  // Its exit status once it has ended, else nothing.
  std::optional<int> exit_status() {
    running();
    return status_;
  }
  void signal(int sig) {
    if (running()) ::kill(own_group_ ? -pid_ : pid_, sig);
  }
  // Exit status, or -1 if it did not end within `limit` (a safety net, not a speed requirement).
  int wait_for(std::chrono::milliseconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (running() && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return status_.value_or(-1);
  }
  // Exit status after SIGTERM; -1 if it had to be killed after `limit`.
  int terminate(std::chrono::milliseconds limit = std::chrono::seconds(10)) {
    signal(SIGTERM);
    const int code = wait_for(limit);
    if (code >= 0) return code;
    signal(SIGKILL);
    wait_for(std::chrono::seconds(5));
    return -1;
  }
  // SIGKILL and reaped: as a crash or a power cut leaves things.
  void kill() {
    signal(SIGKILL);
    wait_for(std::chrono::seconds(5));
  }

 private:
  std::string log_;
  bool own_group_ = false;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

}  // namespace rigcal::test
