#pragma once
// Shared fixtures for the acquisition tests: recorded frames on disk and a rig of fake cameras
// replaying them.

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/rig_config.h"
#include "support/scratch_dir.h"

namespace rigcal::test {

// A reproducible noise image: every pixel differs between seeds, so a mixed-up frame shows.
inline cv::Mat noise_image(int width, int height, int seed, int type = CV_8UC1) {
  cv::Mat img(height, width, type);
  cv::RNG rng(static_cast<std::uint64_t>(seed) * 7919 + 17);
  if (type == CV_8UC1)
    rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  else
    rng.fill(img, cv::RNG::UNIFORM, 0, 4096);
  return img;
}

// dir/<camera>/frame-NN.png for n frames per camera; returns the images written, [camera][k].
inline std::vector<std::vector<cv::Mat>> write_recordings(const std::filesystem::path& dir,
                                                          const std::vector<std::string>& cameras, int n,
                                                          int width, int height) {
  std::vector<std::vector<cv::Mat>> out;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    std::filesystem::create_directories(dir / cameras[c]);
    out.emplace_back();
    for (int k = 0; k < n; ++k) {
      cv::Mat img = noise_image(width, height, int(c) * 1000 + k);
      char name[32];
      std::snprintf(name, sizeof name, "frame-%02d.png", k);
      cv::imwrite((dir / cameras[c] / name).string(), img);
      out.back().push_back(img);
    }
  }
  return out;
}

inline RigConfig fake_rig(const std::filesystem::path& recordings, const std::vector<std::string>& cameras,
                          int width, int height) {
  RigConfig rig;
  rig.name = "test-rig";
  rig.master = cameras.front();
  for (const std::string& name : cameras) {
    CameraConfig c;
    c.name = name;
    c.device = (recordings / name).string();
    c.backend = Backend::kFake;
    c.width = width;
    c.height = height;
    rig.cameras.push_back(c);
  }
  rig.board.cols = 9;
  rig.board.rows = 6;
  rig.board.square_mm = 25;
  rig.trigger.timeout_ms = 300;
  // Generous: triggers go out one camera after another, and a loaded CI host can preempt
  // between them; the spread tests use latency differences far above this.
  rig.trigger.max_spread_ms = 50;
  return rig;
}

inline bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

}  // namespace rigcal::test
