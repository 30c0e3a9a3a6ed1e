#include "rigcal/calib/formats/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace rigcal {

namespace {
[[noreturn]] void throw_errno(const std::string& what, const std::string& path) {
  throw std::system_error(errno, std::generic_category(), what + " " + path);
}
}  // namespace

void fsync_directory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw_errno("cannot open directory", dir);
  if (::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    throw_errno("cannot fsync directory", dir);
  }
  ::close(fd);
}

namespace {

// Writes content to the open fd; on failure closes it and throws naming path.
void write_all(int fd, std::string_view content, const std::string& path,
               const std::string& unlink_on_failure) {
  auto fail = [&](const std::string& what) {
    const int saved = errno;
    ::close(fd);
    if (!unlink_on_failure.empty()) ::unlink(unlink_on_failure.c_str());
    errno = saved;
    throw_errno(what, path);
  };
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
}

}  // namespace

void write_file_synced(const std::string& path, std::string_view content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_errno("cannot create", path);
  write_all(fd, content, path, "");
  if (::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    throw_errno("cannot fsync", path);
  }
  if (::close(fd) != 0) throw_errno("cannot close", path);
}

void write_file_atomically(const std::string& path, std::string_view content, Durability durability) {
  // Unique per process and per call, so threads writing the same path never share a temporary.
  static std::atomic<unsigned long> counter{0};
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(++counter);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_errno("cannot create", tmp);
  write_all(fd, content, path, tmp);
  if (durability == Durability::kDurable && ::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    errno = saved;
    throw_errno("cannot fsync", path);
  }
  if (::close(fd) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    throw_errno("cannot close", path);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    throw_errno("cannot rename into place", path);
  }
  if (durability == Durability::kAtomicOnly) return;
  std::filesystem::path parent = std::filesystem::path(path).parent_path();
  fsync_directory(parent.empty() ? "." : parent.string());
}

void rename_or_throw(const std::string& from, const std::string& to, const std::string& what) {
  if (::rename(from.c_str(), to.c_str()) != 0) throw_errno(what, to);
}

void replace_directory(const std::string& staged, const std::string& final_dir) {
  namespace fs = std::filesystem;
  const fs::path final_path(final_dir);
  const fs::path old =
      final_path.parent_path() / (final_path.filename().string() + ".old-" + std::to_string(::getpid()));
  if (fs::exists(final_path)) fs::rename(final_path, old);
  fs::rename(staged, final_path);
  fs::remove_all(old);
  fsync_directory(final_path.parent_path().empty() ? "." : final_path.parent_path().string());
}

std::string read_file(const std::string& path) {
  // An ifstream opens a directory and reads nothing from it: say what is wrong instead.
  if (std::filesystem::is_directory(path)) {
    throw std::system_error(EISDIR, std::generic_category(), "cannot read " + path);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::system_error(errno ? errno : ENOENT, std::generic_category(), "cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::system_error(EIO, std::generic_category(), "cannot read " + path);
  return ss.str();
}

}  // namespace rigcal
