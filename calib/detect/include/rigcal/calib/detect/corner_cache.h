#pragma once
// A directory of detections so that reruns skip detection. An entry is keyed by the SHA-256 of the
// image file's content and its size, the board counts, the side, every detector option and
// kBoardDetectorVersion; the path and mtime are not part of the key, so a copied or touched file
// still hits while any change to its bytes misses. Entries are written atomically (JSON, one file
// each); an unreadable or corrupt entry is a miss.

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "rigcal/calib/detect/board_detector.h"

namespace rigcal {

std::string corner_cache_key(const std::string& file_bytes, const DetectorOptions& options,
                             const std::string& bayer_pattern);

class CornerCache {
 public:
  explicit CornerCache(std::string dir);  // created on first store

  std::optional<BoardDetection> lookup(const std::string& key) const;
  // Throws on I/O error. Safe to call from several threads (write_file_atomically's temporaries
  // are unique per call). Entries are written atomically but not fsynced: a crash can only lose
  // an entry, which the next run recomputes.
  void store(const std::string& key, const BoardDetection& detection) const;

  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::shared_ptr<std::mutex> store_mutex_ = std::make_shared<std::mutex>();
};

// Reads, decodes and detects, or returns the cached result; unreadable files give found == false
// with the reason from load_image and *readable = false. A cache of nullptr detects every time.
BoardDetection detect_board_in_file(const std::string& path, const DetectorOptions& options,
                                    const std::string& bayer_pattern, const CornerCache* cache,
                                    bool* readable = nullptr);

}  // namespace rigcal
