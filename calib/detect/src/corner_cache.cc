#include "rigcal/calib/detect/corner_cache.h"

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/sha256.h"

namespace rigcal {
namespace {}  // namespace

std::string corner_cache_key(const std::string& file_bytes, const DetectorOptions& o,
                             const std::string& bayer_pattern) {
  std::ostringstream id;
  id.precision(17);
  id << "rigcal-detect v" << kBoardDetectorVersion << " content " << sha256_hex(file_bytes) << " size "
     << file_bytes.size() << " board " << o.cols << "x" << o.rows << " side " << to_string(o.side)
     << " unique " << o.need_unique_orientation << " edge " << o.max_edge_width_px << " area "
     << o.min_area_fraction << " tilt " << o.max_tilt_deg << " margin " << o.border_margin_px << " f "
     << o.focal_px << " bayer " << bayer_pattern;
  return sha256_hex(id.str());
}

CornerCache::CornerCache(std::string dir) : dir_(std::move(dir)) {}

std::optional<BoardDetection> CornerCache::lookup(const std::string& key) const {
  const std::string path = dir_ + "/" + key + ".json";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(path));
    if (j.at("key").get<std::string>() != key) return std::nullopt;
    BoardDetection d;
    d.found = j.at("found").get<bool>();
    d.reason = j.at("reason").get<std::string>();
    for (const auto& p : j.at("corners")) d.corners.emplace_back(p.at(0).get<float>(), p.at(1).get<float>());
    d.orientation_unique = j.at("orientation_unique").get<bool>();
    d.sharpness = j.at("sharpness").get<double>();
    d.area_fraction = j.at("area_fraction").get<double>();
    d.tilt_deg = j.at("tilt_deg").get<double>();
    d.luminance = j.at("luminance").get<std::string>();
    d.method = j.at("method").get<std::string>();
    d.note = j.at("note").get<std::string>();
    d.elapsed_ms = j.at("elapsed_ms").get<double>();
    return d;
  } catch (const std::exception&) {
    return std::nullopt;  // a corrupt entry is only a miss: it is rewritten after detection
  }
}

void CornerCache::store(const std::string& key, const BoardDetection& d) const {
  {
    const std::lock_guard<std::mutex> lock(*store_mutex_);
    std::filesystem::create_directories(dir_);
  }
  nlohmann::json corners = nlohmann::json::array();
  for (const auto& p : d.corners) corners.push_back({p.x, p.y});
  const nlohmann::json j = {{"key", key},
                            {"detector_version", kBoardDetectorVersion},
                            {"found", d.found},
                            {"reason", d.reason},
                            {"corners", corners},
                            {"orientation_unique", d.orientation_unique},
                            {"sharpness", d.sharpness},
                            {"area_fraction", d.area_fraction},
                            {"tilt_deg", d.tilt_deg},
                            {"luminance", d.luminance},
                            {"method", d.method},
                            {"note", d.note},
                            {"elapsed_ms", d.elapsed_ms}};
  write_file_atomically(dir_ + "/" + key + ".json", j.dump(), Durability::kAtomicOnly);
}

BoardDetection detect_board_in_file(const std::string& path, const DetectorOptions& options,
                                    const std::string& bayer_pattern, const CornerCache* cache,
                                    bool* readable) {
  validate_detector_options(options);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  auto unreadable = [&](const std::string& why) {
    if (readable) *readable = false;
    BoardDetection d;
    d.reason = why;
    d.elapsed_ms = elapsed();
    return d;
  };
  // A hit needs the bytes only: entries are stored only for files that decoded.
  LoadedImage img = read_image_file(path);
  if (!img.error.empty()) return unreadable(img.error);
  std::string key;
  if (cache) {
    key = corner_cache_key(img.bytes, options, bayer_pattern);
    if (auto hit = cache->lookup(key)) {
      if (readable) *readable = true;
      hit->method = "cached " + hit->method;
      hit->elapsed_ms = elapsed();
      return *hit;
    }
  }
  decode_image(&img);
  if (!img.error.empty()) return unreadable(img.error);
  if (readable) *readable = true;
  BoardDetection d = detect_board(img.image, options, bayer_pattern);
  if (cache) cache->store(key, d);
  d.elapsed_ms = elapsed();
  return d;
}

}  // namespace rigcal
