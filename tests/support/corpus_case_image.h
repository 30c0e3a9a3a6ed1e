#pragma once
// What the detection tests and the detector benchmark do with a hard-corpus case
// (detection_corpus.h): decode its stored bytes as a session file would be decoded, and score
// corners against its truth.

#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/sim/detection_corpus.h"

namespace rigcal::test {

// The stored image, decoded by the detector's own decoder; `error` says why it could not be.
inline LoadedImage decode_case(const CorpusCase& c) {
  LoadedImage img;
  img.bytes = c.file_bytes;
  decode_image(&img);
  return img;
}

// Mean distance from each found corner to its nearest true corner: OpenCV's detectors number the
// grid their own way, so ids cannot pair them (ids are checked by board_detector_hard_corpus_test).
// Neighbours are at least 8 px apart and errors below 1 px, so the nearest is the right one.
inline double mean_nearest_error(const std::vector<cv::Point2f>& found,
                                 const std::vector<cv::Point2f>& truth) {
  double sum = 0;
  for (const cv::Point2f& p : found) {
    double best = 1e30;
    for (const cv::Point2f& q : truth) best = std::min(best, static_cast<double>(cv::norm(p - q)));
    sum += best;
  }
  return found.empty() ? 0 : sum / static_cast<double>(found.size());
}

}  // namespace rigcal::test
