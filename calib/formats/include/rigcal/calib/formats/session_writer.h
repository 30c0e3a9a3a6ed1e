#pragma once
// Commits sets to a session directory atomically: a set is written under sets/.tmp-NNNNNN,
// every file and the directory fsynced, then renamed to sets/NNNNNN. A crash at any moment
// leaves either no trace of the set or the whole set. Ids never repeat and leave no gaps, also
// across reopening (deleted sets move to trash/ and keep their id).

#include <functional>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

#include <opencv2/core.hpp>

#include "rigcal/calib/formats/session.h"

namespace rigcal {

// The set was renamed into place (it is visible and its id consumed) but syncing sets/ failed:
// it may not survive a power cut. Report it as stored but not durable, never as "nothing stored".
class SetNotDurable : public std::system_error {
 public:
  SetNotDurable(int id, const std::system_error& cause)
      : std::system_error(cause.code(),
                          "set " + std::to_string(id) + " is stored but not durable: " + cause.what()),
        id_(id) {}
  int id() const { return id_; }

 private:
  int id_;
};

class SessionWriter {
 public:
  // Creates the session (writing session.yaml) or reopens it: removes leftover temporaries and
  // continues numbering after the highest id found in sets/ or trash/.
  SessionWriter(const std::string& session_dir, const SessionInfo& info);

  const std::string& dir() const { return dir_; }
  int next_set_id() const;

  // Writes images[k] (PNG, 16-bit for >8-bit data) as set.frames[k].file, then set.yaml; assigns
  // and returns the id. Throws std::system_error (disk full, ...) leaving no partial set and not
  // consuming the id, or SetNotDurable when only the final directory sync failed.
  int commit_set(SetRecord set, const std::vector<cv::Mat>& images);

  // Fault injection for tests: replaces fsync_directory() for the sync that makes a commit durable.
  void set_directory_sync(std::function<void(const std::string&)> sync) { sync_directory_ = std::move(sync); }

  // Moves sets/NNNNNN to trash/NNNNNN. Throws std::invalid_argument if no such set.
  void delete_set(int id);

 private:
  std::string dir_;
  int png_compression_;
  mutable std::mutex mutex_;
  int next_id_;
  std::function<void(const std::string&)> sync_directory_;
};

}  // namespace rigcal
