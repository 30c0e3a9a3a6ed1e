#pragma once
// Under ThreadSanitizer, OpenCV's parallel loops and the daemon's TBB arena (the board check of a
// set) run on the calling thread. They otherwise run on TBB's workers; neither library is built
// with TSan, so the synchronisation between a worker and the caller is invisible to it and every
// buffer a loop allocates, and every result a worker hands back, reads as a race (a suppression
// narrow enough to keep rigcal's own races visible cannot cover those). With the loops serial,
// every thread TSan sees is rigcal's, and those it checks completely.

#include <oneapi/tbb/global_control.h>
#include <opencv2/core/utility.hpp>

namespace rigcal::test {

#if defined(__SANITIZE_THREAD__)
inline const bool kThirdPartyLoopsSerial = [] {
  cv::setNumThreads(1);
  static const oneapi::tbb::global_control one_thread(oneapi::tbb::global_control::max_allowed_parallelism,
                                                      1);
  return true;
}();
#endif

}  // namespace rigcal::test
