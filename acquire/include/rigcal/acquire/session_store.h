#pragma once
// Stores captured sets in the session layout (calib/session.h) through SessionWriter: each set
// is written under a temporary name, fsynced and renamed, so a crash or power cut leaves no half
// set visible; ids have no gaps and are never reused, also across reopening. Images are PNG at
// the rig's (fast) compression level, 16-bit for >8-bit formats, Bayer raw with its pattern in
// set.yaml.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rigcal/acquire/rig_capture.h"
#include "rigcal/acquire/session_lock.h"
#include "rigcal/calib/formats/session_writer.h"

namespace rigcal {

// The set.yaml record of one captured frame.
FrameRecord to_frame_record(const Frame& frame);
// motion_px: per camera, how far its corners moved just before the set (board_motion.h), where known.
SetRecord to_set_record(const CapturedSet& set, const std::map<std::string, double>& motion_px = {});

// A new, not yet existing directory under root named by the UTC time: root/YYYYmmdd-HHMMSS[-N].
std::string new_session_dir(const std::string& root);

class SessionStore {
 public:
  // Creates the session (session.yaml records rig) or reopens it (numbering continues), holding
  // its lock (session_lock.h) for the lifetime of the store.
  SessionStore(const std::string& session_dir, const RigConfig& rig);

  const std::string& dir() const { return writer_.dir(); }
  int next_set_id() const { return writer_.next_set_id(); }

  // Commits a complete set; returns its id. std::invalid_argument for a rejected set;
  // std::system_error (disk full, ...) leaves no partial set and does not consume the id;
  // SetNotDurable: the set is stored (visible, id consumed) but its directory sync failed.
  int commit(const CapturedSet& set, const std::map<std::string, double>& motion_px = {});
  // Fault injection for tests (SessionWriter::set_directory_sync).
  void set_directory_sync(std::function<void(const std::string&)> sync) {
    writer_.set_directory_sync(std::move(sync));
  }
  void delete_set(int id) { writer_.delete_set(id); }
  std::vector<int> set_ids() const;

 private:
  SessionLock lock_;  // before writer_: the writer cleans up temporaries only under the lock
  SessionWriter writer_;
};

}  // namespace rigcal
