// The sets' index the daemon answers list_sets from: loaded from the session at start, each
// set's board check recorded in SESSION/quality.jsonl.

#include "rigcal/acquire/acquisition_daemon.h"

#include <fcntl.h>
#include <unistd.h>

#include <charconv>
#include <fstream>
#include <system_error>

#include <spdlog/spdlog.h>

#include "rigcal/calib/formats/atomic_file.h"

namespace rigcal {

using nlohmann::json;

namespace {

void append_line_synced(const std::string& path, const std::string& line) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "cannot open");
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw std::system_error(err, std::generic_category(), "cannot append");
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!synced) throw std::system_error(err, std::generic_category(), "cannot fsync");
}

}  // namespace

// SESSION/quality.jsonl: one line per set ({"set":ID,"frames":{...}}), appended and synced, so
// that the cost per set does not grow with the session. The last line for an id wins.
void AcquisitionDaemon::record_quality(int id, const json& frames) {
  const std::string path = store_->dir() + "/quality.jsonl";
  try {
    append_line_synced(path, to_line(json{{"set", id}, {"frames", frames}}));
  } catch (const std::exception& e) {
    spdlog::warn("{}: quality of set {} not recorded: {}", path, id, e.what());
  }
}

// Every set.yaml of the session, then the board checks the daemons that captured them recorded.
void AcquisitionDaemon::load_sets() {
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (int id : store_->set_ids()) {
    SetRecord rec;
    try {
      rec = load_set_record(store_->dir() + "/sets/" + set_dir_name(id));
    } catch (const std::exception& e) {
      spdlog::warn("set {}: {}", id, e.what());
    }
    rec.id = id;
    sets_.put(rec);
  }
  // Sessions of older daemons kept one object rewritten whole: read it first, the log overrides.
  try {
    const json q = json::parse(read_file(store_->dir() + "/quality.json"));
    if (q.is_object()) {
      for (const auto& [key, frames] : q.items()) {
        int id = 0;
        const auto [end, error] = std::from_chars(key.data(), key.data() + key.size(), id);
        if (error == std::errc() && end == key.data() + key.size()) sets_.set_quality(id, frames);
      }
    }
  } catch (const std::exception&) {
    // none: a session of this daemon, or a new one
  }
  std::ifstream log(store_->dir() + "/quality.jsonl");
  for (std::string line; std::getline(log, line);) {
    // A line cut by a crash mid-append is not JSON: that set's quality is simply unknown.
    const json entry = json::parse(line, nullptr, false);
    if (entry.is_object() && entry.contains("set") && entry["set"].is_number_integer() &&
        entry.contains("frames")) {
      sets_.set_quality(entry["set"].get<int>(), entry["frames"]);
    }
  }
}

}  // namespace rigcal
