#include "rigcal/acquire/session_store.h"

#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "rigcal/acquire/pixel_format.h"

namespace rigcal {

namespace fs = std::filesystem;

FrameRecord to_frame_record(const Frame& frame) {
  FrameRecord r;
  r.camera = frame.camera;
  r.file = frame.camera + ".png";
  r.serial = frame.serial;
  r.frame_id = frame.frame_id;
  r.device_timestamp_ns = frame.device_timestamp_ns;
  r.system_timestamp_ns = frame.system_timestamp_ns;
  r.exposure_us = frame.exposure_us;
  r.gain = frame.gain;
  r.status = to_string(frame.status);
  r.pixel_format = frame.pixel_format;
  r.bayer_pattern = pixel_format_info(frame.pixel_format).bayer_pattern;
  return r;
}

SetRecord to_set_record(const CapturedSet& set, const std::map<std::string, double>& motion_px) {
  SetRecord r;
  r.kind = set.kind;
  r.camera = set.camera;
  for (const Frame& f : set.frames) {
    r.frames.push_back(to_frame_record(f));
    if (auto it = motion_px.find(f.camera); it != motion_px.end()) r.frames.back().motion_px = it->second;
  }
  r.spread_ms = set.spread_ms;
  return r;
}

std::string new_session_dir(const std::string& root) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
  fs::path dir = fs::path(root) / stamp;
  for (int n = 2; fs::exists(dir); ++n) dir = fs::path(root) / (std::string(stamp) + "-" + std::to_string(n));
  return dir.string();
}

namespace {
SessionInfo make_info(const RigConfig& rig) {
  SessionInfo info;
  info.rig = rig;
  info.created = now_iso8601();
  info.rigcal_version = rigcal_version();
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) == 0) info.host = host;
  return info;
}
}  // namespace

SessionStore::SessionStore(const std::string& session_dir, const RigConfig& rig)
    : lock_(session_dir), writer_(session_dir, make_info(rig)) {}

int SessionStore::commit(const CapturedSet& set, const std::map<std::string, double>& motion_px) {
  if (!set.complete)
    throw std::invalid_argument("refusing to store an incomplete set: " +
                                (set.reason.empty() ? std::string("no frames") : set.reason));
  std::vector<cv::Mat> images;
  for (const Frame& f : set.frames) images.push_back(f.image);
  return writer_.commit_set(to_set_record(set, motion_px), images);
}

std::vector<int> SessionStore::set_ids() const { return list_set_ids(writer_.dir()); }

}  // namespace rigcal
