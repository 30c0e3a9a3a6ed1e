#include "rigcal/app/calibration_job.h"

#include <chrono>

namespace rigcal::app {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

const char* to_string(CalibrationJob::State state) {
  switch (state) {
    case CalibrationJob::State::kIdle:
      return "idle";
    case CalibrationJob::State::kRunning:
      return "running";
    case CalibrationJob::State::kDone:
      return "done";
    case CalibrationJob::State::kFailed:
      return "failed";
  }
  return "?";
}

CalibrationJob::~CalibrationJob() {
  if (thread_.joinable()) thread_.join();
}

bool CalibrationJob::start(PipelineOptions options) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (snap_.state == State::kRunning) return false;
  if (thread_.joinable()) thread_.join();  // finished: its state is already published
  snap_ = Snapshot{};
  snap_.state = State::kRunning;
  started_ = now_s();
  options.progress = [this](const PipelineProgress& p) {
    std::lock_guard<std::mutex> l(mutex_);
    snap_.progress = p;
    if (!p.message.empty()) snap_.log.push_back("[" + p.stage + "] " + p.message);
  };
  thread_ = std::thread([this, options = std::move(options)] {
    std::optional<PipelineResult> result;
    std::string error;
    try {
      result = run_calibration_pipeline(options);
    } catch (const std::exception& e) {
      error = e.what();
    }
    std::lock_guard<std::mutex> l(mutex_);
    snap_.elapsed_s = now_s() - started_;
    if (result) {
      snap_.result = std::move(result);
      snap_.state = State::kDone;
    } else {
      snap_.error = error;
      snap_.state = State::kFailed;
    }
  });
  return true;
}

CalibrationJob::Snapshot CalibrationJob::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Snapshot s = snap_;
  if (s.state == State::kRunning) s.elapsed_s = now_s() - started_;
  return s;
}

bool CalibrationJob::running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snap_.state == State::kRunning;
}

}  // namespace rigcal::app
