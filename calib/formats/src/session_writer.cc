#include "rigcal/calib/formats/session_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <future>
#include <stdexcept>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/atomic_file.h"

namespace rigcal {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTempPrefix = ".tmp-";

// Highest numeric set directory name in dir (0 when none). Any all-digit name counts, complete
// or not, so that an id once visible is never handed out again.
int highest_id(const fs::path& dir) {
  int highest = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name.size() > 9 ||
        !std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    highest = std::max(highest, std::stoi(name));
  }
  if (ec) throw std::system_error(ec, "cannot list " + dir.string());
  return highest;
}

void remove_temporaries(const fs::path& dir) {
  std::vector<fs::path> leftovers;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.find(kTempPrefix) != std::string::npos) leftovers.push_back(it->path());
  }
  if (ec) throw std::system_error(ec, "cannot list " + dir.string());
  for (const auto& p : leftovers) {
    fs::remove_all(p, ec);
    if (ec) throw std::system_error(ec, "cannot remove leftover " + p.string());
  }
}

void make_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::system_error(ec, "cannot create directory " + dir.string());
}

}  // namespace

SessionWriter::SessionWriter(const std::string& session_dir, const SessionInfo& info)
    : dir_(session_dir), png_compression_(std::clamp(info.rig.storage.png_compression, 0, 9)) {
  const fs::path root(dir_);
  make_dir(root / "sets");
  make_dir(root / "trash");
  remove_temporaries(root);
  remove_temporaries(root / "sets");
  remove_temporaries(root / "trash");
  if (!fs::exists(root / "session.yaml"))
    write_file_atomically((root / "session.yaml").string(), session_info_to_yaml(info));
  fsync_directory(root.string());
  next_id_ = std::max(highest_id(root / "sets"), highest_id(root / "trash")) + 1;
}

int SessionWriter::next_set_id() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_id_;
}

int SessionWriter::commit_set(SetRecord set, const std::vector<cv::Mat>& images) {
  if (images.size() != set.frames.size())
    throw std::invalid_argument("commit_set: " + std::to_string(images.size()) + " images for " +
                                std::to_string(set.frames.size()) + " frame records");
  for (size_t k = 0; k < images.size(); ++k) {
    FrameRecord& frame = set.frames[k];
    if (frame.file.empty()) frame.file = frame.camera + ".png";
    if (frame.file.find('/') != std::string::npos || frame.file.rfind('.', 0) == 0)
      throw std::invalid_argument("commit_set: bad file name '" + frame.file + "' for camera " +
                                  frame.camera);
    const cv::Mat& img = images[k];
    if (img.empty() || (img.depth() != CV_8U && img.depth() != CV_16U))
      throw std::invalid_argument("commit_set: camera " + frame.camera +
                                  ": image must be non-empty 8- or 16-bit");
  }
  // Encode before taking the lock, one camera per thread: it is the slow part (a 5 MP frame
  // takes tens of ms even at the fastest level) and touches no shared state.
  std::vector<std::vector<uchar>> encoded(images.size());
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, png_compression_};
  std::vector<std::future<bool>> jobs;
  for (size_t k = 0; k < images.size(); ++k)
    jobs.push_back(std::async(std::launch::async,
                              [&, k] { return cv::imencode(".png", images[k], encoded[k], params); }));
  for (size_t k = 0; k < images.size(); ++k)
    if (!jobs[k].get())
      throw std::invalid_argument("commit_set: camera " + set.frames[k].camera + ": PNG encoding failed");
  if (set.created.empty()) set.created = now_iso8601();

  std::lock_guard<std::mutex> lock(mutex_);
  set.id = next_id_;
  const fs::path sets = fs::path(dir_) / "sets";
  const fs::path tmp = sets / (kTempPrefix + set_dir_name(set.id));
  const fs::path final_dir = sets / set_dir_name(set.id);
  std::error_code ec;
  fs::remove_all(tmp, ec);
  try {
    if (!fs::create_directory(tmp, ec) || ec)
      throw std::system_error(ec ? ec : std::make_error_code(std::errc::file_exists),
                              "cannot create directory " + tmp.string());
    for (size_t k = 0; k < encoded.size(); ++k)
      write_file_synced(
          (tmp / set.frames[k].file).string(),
          std::string_view(reinterpret_cast<const char*>(encoded[k].data()), encoded[k].size()));
    const std::string yaml = set_record_to_yaml(set);
    write_file_synced((tmp / "set.yaml").string(), yaml);
    fsync_directory(tmp.string());
    rename_or_throw(tmp.string(), final_dir.string(), "cannot rename into place");
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  // The set is visible from here on: its id is consumed even if the fsync below fails.
  ++next_id_;
  try {
    if (sync_directory_)
      sync_directory_(sets.string());
    else
      fsync_directory(sets.string());
  } catch (const std::system_error& e) {
    throw SetNotDurable(set.id, e);
  }
  return set.id;
}

void SessionWriter::delete_set(int id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const fs::path from = fs::path(dir_) / "sets" / set_dir_name(id);
  const fs::path to = fs::path(dir_) / "trash" / set_dir_name(id);
  if (id <= 0 || !fs::is_directory(from))
    throw std::invalid_argument("delete_set: no set " + std::to_string(id) + " in " + dir_);
  rename_or_throw(from.string(), to.string(), "cannot move set to trash");
  fsync_directory((fs::path(dir_) / "trash").string());
  fsync_directory((fs::path(dir_) / "sets").string());
}

}  // namespace rigcal
