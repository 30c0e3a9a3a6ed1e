#pragma once
// The Calibrate panel's worker: runs the same pipeline as rigcal-run
// (rigcal/calib/pipeline/calibration_pipeline.h) on a session in its own thread and publishes progress
// and the outcome for the UI to poll.

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "rigcal/calib/pipeline/calibration_pipeline.h"

namespace rigcal::app {

class CalibrationJob {
 public:
  enum class State { kIdle, kRunning, kDone, kFailed };

  struct Snapshot {
    State state = State::kIdle;
    PipelineProgress progress;
    std::vector<std::string> log;  // one line per progress message
    std::optional<PipelineResult> result;
    std::string error;
    double elapsed_s = 0;
  };

  CalibrationJob() = default;
  ~CalibrationJob();  // waits for a running pipeline (it cannot be interrupted)
  CalibrationJob(const CalibrationJob&) = delete;
  CalibrationJob& operator=(const CalibrationJob&) = delete;

  // False when one is already running.
  bool start(PipelineOptions options);
  Snapshot snapshot() const;
  bool running() const;

 private:
  mutable std::mutex mutex_;
  Snapshot snap_;
  double started_ = 0;
  std::thread thread_;
};

const char* to_string(CalibrationJob::State state);

}  // namespace rigcal::app
