#pragma once
// Under ThreadSanitizer, OpenCV's parallel loops run on the calling thread. They otherwise run
// on TBB's workers; neither library is built with TSan, so the synchronisation between a worker
// and the caller is invisible to it and every buffer a loop allocates reads as a race. With the
// loops serial, every thread TSan sees is rigcal's, and those it checks completely.

#include <opencv2/core/utility.hpp>

namespace rigcal::test {

#if defined(__SANITIZE_THREAD__)
inline const bool kOpenCvLoopsSerial = [] {
  cv::setNumThreads(1);
  return true;
}();
#endif

}  // namespace rigcal::test
