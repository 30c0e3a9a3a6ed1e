// The capture worker: sets (trigger, board check, commit), features and reloads, one at a time.

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "rigcal/acquire/acquisition_daemon.h"
#include "rigcal/acquire/aravis_camera.h"
#include "rigcal/acquire/live_guidance.h"
#include "rigcal/acquire/pixel_format.h"
#include "rigcal/calib/detect/rig_detector_options.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal {

using nlohmann::json;

namespace {

const char* feature_name(const Camera& camera, Feature feature) {
  if (const auto* a = dynamic_cast<const AravisCamera*>(&camera)) {
    return feature == Feature::kExposureUs ? a->exposure_feature().c_str() : a->gain_feature().c_str();
  }
  return feature == Feature::kExposureUs ? "ExposureTime" : "Gain";
}

std::string number_text(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

}  // namespace

void AcquisitionDaemon::apply_feature(std::size_t index, Feature feature, double value, double* read_back) {
  Camera& cam = capture_->camera(index);
  const std::string name = feature_name(cam, feature);
  std::string text = number_text(value);
  if (name == "GainRaw") text = std::to_string(std::lround(value));  // ace GigE: integer raw gain
  cam.set_feature(name, text);
  if (read_back) {
    try {
      *read_back = std::stod(cam.get_feature(name));
    } catch (const std::invalid_argument&) {
      *read_back = value;
    }
  }
}

json AcquisitionDaemon::set_feature(const Request& req) {
  const std::size_t index = static_cast<std::size_t>(rig_.camera_index(req.camera));
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!cameras_[index].connected) {
      return error_reply(req.id, "refused: camera " + req.camera + " is disconnected (" +
                                     cameras_[index].last_error +
                                     "); the value is applied when it comes back only through reload");
    }
  }
  double applied = req.value;
  try {
    ++captures_waiting_;
    std::lock_guard<std::mutex> rig_lock(rig_mutex_);
    --captures_waiting_;
    apply_feature(index, req.feature, req.value, &applied);
  } catch (const std::exception& e) {
    return error_reply(req.id, std::string("camera ") + req.camera + " refused " + to_string(req.feature) +
                                   " " + number_text(req.value) + ": " + e.what());
  }
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    (req.feature == Feature::kExposureUs ? cameras_[index].exposure_us : cameras_[index].gain_db) = applied;
  }
  spdlog::info("{}: {} = {}", req.camera, to_string(req.feature), applied);
  return ok_reply(req.id, protocol::SetFeatureResult{req.camera, to_string(req.feature), applied});
}

json AcquisitionDaemon::reload() {
  RigConfig fresh;
  try {
    fresh = load_rig_config(options_.config_path);
  } catch (const std::exception& e) {
    return json{{"error", std::string("rig file not reloaded, nothing changed: ") + e.what()}};
  }
  protocol::ReloadResult result;
  bool same_cameras = fresh.cameras.size() == rig_.cameras.size();
  for (std::size_t i = 0; same_cameras && i < fresh.cameras.size(); ++i) {
    same_cameras = fresh.cameras[i].name == rig_.cameras[i].name &&
                   fresh.cameras[i].device == rig_.cameras[i].device &&
                   fresh.cameras[i].backend == rig_.cameras[i].backend;
  }
  if (!same_cameras) result.not_applied.push_back("cameras added, removed or changed need a restart");
  if (fresh.trigger.mode != rig_.trigger.mode) result.not_applied.push_back("trigger.mode needs a restart");
  if (fresh.daemon.socket != rig_.daemon.socket)
    result.not_applied.push_back("daemon.socket needs a restart");
  for (const CameraConfig& c : fresh.cameras) {
    const int index = rig_.camera_index(c.name);
    if (index < 0) continue;
    const std::size_t i = static_cast<std::size_t>(index);
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      cameras_[i].exposure_us = c.exposure_us;
      cameras_[i].gain_db = c.gain_db;
      if (!cameras_[i].connected) {
        result.errors.push_back("camera " + c.name +
                                " is disconnected; it gets these values when it reconnects");
        continue;
      }
    }
    double exposure = c.exposure_us;
    double gain = c.gain_db;
    try {
      ++captures_waiting_;
      std::lock_guard<std::mutex> rig_lock(rig_mutex_);
      --captures_waiting_;
      apply_feature(i, Feature::kExposureUs, c.exposure_us, &exposure);
      apply_feature(i, Feature::kGainDb, c.gain_db, &gain);
      result.applied.push_back({c.name, exposure, gain});
      std::lock_guard<std::mutex> lock(state_mutex_);
      cameras_[i].exposure_us = exposure;
      cameras_[i].gain_db = gain;
    } catch (const std::exception& e) {
      result.errors.push_back("camera " + c.name + ": " + e.what());
    }
  }
  spdlog::info("reloaded exposure/gain from {}: {} cameras applied, {} errors", options_.config_path,
               result.applied.size(), result.errors.size());
  return json(result);
}

Sighting AcquisitionDaemon::detect(const Frame& frame, bool global) const {
  // rigcal-run's decision on the full-resolution frame (docs/detection.md, "One decision
  // everywhere"): shrinking it first would refuse boards of small squares and scale the blur gate.
  Sighting s;
  const DetectorOptions opts = rig_detector_options(rig_, rig_.camera_index(frame.camera),
                                                    global ? SetKind::kGlobal : SetKind::kIntrinsic);
  try {
    s.detection = detect_board(frame.image, opts, pixel_format_info(frame.pixel_format).bayer_pattern);
  } catch (const std::exception& e) {
    s.detection.found = false;
    s.detection.reason = std::string("detector failed: ") + e.what();
  }
  return s;
}

// The capture request's first stage: every camera the set needs must be connected.
std::optional<std::string> AcquisitionDaemon::refuse_disconnected(const Request& req) const {
  const bool global = req.cmd == Command::kCaptureGlobal;
  std::lock_guard<std::mutex> lock(state_mutex_);
  std::vector<std::string> refused;
  for (const CameraState& s : cameras_) {
    if ((global || s.name == req.camera) && !s.connected) {
      refused.push_back("camera " + s.name + " is disconnected (" + s.last_error + ")");
    }
  }
  if (refused.empty()) return std::nullopt;
  return "refused: " + join(refused, "; ");
}

// Triggers the set's cameras under the rig lock (the pump yields meanwhile) and counts what
// arrived and what went missing in the cameras' published state.
CapturedSet AcquisitionDaemon::trigger_and_collect(const Request& req) {
  const bool global = req.cmd == Command::kCaptureGlobal;
  CapturedSet set;
  {
    ++captures_waiting_;
    std::lock_guard<std::mutex> rig_lock(rig_mutex_);
    --captures_waiting_;
    set = capture_->capture(global ? std::string() : req.camera);
  }
  // The board is moved between sets (and a replay of recorded sets changes image here): its
  // motion starts again from the frames after this trigger.
  for (std::size_t c : set_cameras(req)) motion_->reset(c, set.trigger_time_ns);
  std::lock_guard<std::mutex> lock(state_mutex_);
  for (const Frame& f : set.frames) {
    const int i = rig_.camera_index(f.camera);
    if (i < 0) continue;
    CameraState& s = cameras_[static_cast<std::size_t>(i)];
    s.arrivals.push_back(set.received_time_ns);
    s.seq++;
  }
  for (const CameraProblem& p : set.problems) {
    const int i = rig_.camera_index(p.camera);
    if (i >= 0 && p.cause == RejectCause::kMissing) cameras_[static_cast<std::size_t>(i)].missing++;
  }
  return set;
}

// An incomplete set: lost cameras are noted (and announced), the reply says why nothing is stored.
std::string AcquisitionDaemon::incomplete_set_error(const CapturedSet& set) {
  for (const CameraProblem& p : set.problems) {
    const int i = rig_.camera_index(p.camera);
    if (i >= 0 && p.cause == RejectCause::kDisconnected)
      note_connection(static_cast<std::size_t>(i), false, p.message);
  }
  for (const CameraProblem& p : set.problems) {
    if (p.cause == RejectCause::kDisconnected) {
      return "refused: camera " + p.camera + " is disconnected (" + p.message + "); nothing stored";
    }
  }
  return "capture failed: " + set.reason + "; nothing stored";
}

// rigcal-run's detection of each captured frame, all frames at once on the board check's arena.
AcquisitionDaemon::BoardCheck AcquisitionDaemon::check_board(const CapturedSet& set, bool global) {
  BoardCheck check;
  check.sightings.resize(set.frames.size());
  board_checks_.execute([&] {
    oneapi::tbb::parallel_for(
        oneapi::tbb::blocked_range<std::size_t>(0, set.frames.size(), 1),
        [&](const oneapi::tbb::blocked_range<std::size_t>& r) {
          for (std::size_t k = r.begin(); k != r.end(); ++k)
            check.sightings[k] = detect(set.frames[k], global);
        },
        oneapi::tbb::simple_partitioner());
  });
  check.frame_quality = json::object();
  const int expected = rig_.board.cols * rig_.board.rows;
  for (std::size_t k = 0; k < set.frames.size(); ++k) {
    const Sighting& s = check.sightings[k];
    check.frame_quality[set.frames[k].camera] = sighting_quality(s, expected);
    if (!s.detection.found) {
      check.blind.push_back(
          "camera " + set.frames[k].camera + " does not see the whole board: " +
          (s.detection.reason.empty() ? std::string("no board found") : s.detection.reason));
    }
  }
  return check;
}

// Commits the set to the session and to the sets' index. Throws CommitFailed when nothing was
// stored; a set stored but not synced is committed with not_durable saying why.
AcquisitionDaemon::CommittedSet AcquisitionDaemon::write_set(const CapturedSet& set,
                                                             const json& frame_quality,
                                                             const std::map<std::string, double>& motion_px) {
  CommittedSet done;
  try {
    done.id = store_->commit(set, motion_px);
  } catch (const SetNotDurable& e) {
    // Visible in sets/ and in list_sets: say so, never "nothing stored".
    done.id = e.id();
    done.not_durable = e.what();
    spdlog::error("{}", done.not_durable);
  } catch (const std::exception& e) {
    throw CommitFailed(std::string("capture failed: cannot write set: ") + e.what() + "; nothing stored");
  }
  try {
    done.record = load_set_record(store_->dir() + "/sets/" + set_dir_name(done.id));
  } catch (const std::exception&) {
    done.record = to_set_record(set, motion_px);
    if (done.record.created.empty()) done.record.created = now_iso8601();
  }
  done.record.id = done.id;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    sets_.put(done.record, frame_quality);
    done.entry = *sets_.entry(done.id);
    done.sets = sets_.size();
  }
  record_quality(done.id, frame_quality);
  return done;
}

// The corners of every camera that saw the whole board, for the live guidance's next update.
void AcquisitionDaemon::feed_guidance(int id, const Request& req, const CapturedSet& set,
                                      const std::vector<Sighting>& sightings) {
  const bool global = req.cmd == Command::kCaptureGlobal;
  LiveSet live;
  live.set = id;
  live.intrinsic = !global;
  live.camera = global ? -1 : rig_.camera_index(req.camera);
  const std::size_t corners = static_cast<std::size_t>(rig_.board.cols * rig_.board.rows);
  for (std::size_t k = 0; k < set.frames.size(); ++k) {
    const BoardDetection& d = sightings[k].detection;
    const int camera = rig_.camera_index(set.frames[k].camera);
    if (!d.found || d.corners.size() != corners || camera < 0) continue;
    RigObservation v;
    v.set = id;
    v.camera = camera;
    for (std::size_t c = 0; c < corners; ++c) {
      v.ids.push_back(static_cast<int>(c));
      v.pixels.emplace_back(d.corners[c].x, d.corners[c].y);
    }
    live.views.push_back(std::move(v));
  }
  guidance_->add(std::move(live));
}

json AcquisitionDaemon::capture(const Request& req) {
  const bool global = req.cmd == Command::kCaptureGlobal;
  if (std::optional<std::string> refusal = refuse_disconnected(req)) return error_reply(req.id, *refusal);

  const std::vector<std::size_t> cameras = set_cameras(req);
  if (req.wait_still_s > 0) {
    if (std::optional<std::string> refusal = wait_still(req, cameras)) return error_reply(req.id, *refusal);
  }
  // What the previews say of the board just before the trigger: recorded with the set, and above
  // quality.max_motion_px a refusal unless forced.
  const std::vector<CameraMotion> motion = motion_now(cameras);
  if (!req.force) {
    if (std::optional<std::string> refusal = refuse_moving(cameras, motion)) {
      json reply = error_reply(req.id, *refusal);
      reply["forceable"] = true;
      return reply;
    }
  }
  std::map<std::string, double> motion_px;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    if (motion[k].known) motion_px[names_[cameras[k]]] = std::round(motion[k].motion_px * 1000) / 1000;
  }

  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const CapturedSet set = trigger_and_collect(req);
  const auto t_captured = Clock::now();
  if (!set.complete) return error_reply(req.id, incomplete_set_error(set));

  const BoardCheck check = check_board(set, global);
  if (req.check_board && !check.blind.empty()) {
    return error_reply(req.id, "refused: " + join(check.blind, "; ") +
                                   " (nothing stored; check_board:false stores it anyway)");
  }

  const auto t_checked = Clock::now();
  CommittedSet done;
  try {
    done = write_set(set, check.frame_quality, motion_px);
  } catch (const CommitFailed& e) {
    return error_reply(req.id, e.what());
  }
  feed_guidance(done.id, req, set, check.sightings);

  auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  spdlog::info(
      "set {} ({}{}) committed, spread {:.2f} ms; capture {:.0f} ms, board check {:.0f} ms, write {:.0f} ms",
      done.id, to_string(done.record.kind), done.record.camera.empty() ? "" : " " + done.record.camera,
      set.spread_ms, ms(t_captured - t_start), ms(t_checked - t_captured), ms(Clock::now() - t_checked));
  broadcast_event(protocol::SetsEvent{"added", done.id, to_string(done.record.kind), done.record.camera,
                                      store_->next_set_id(), done.sets});
  protocol::CaptureResult reply{std::move(done.entry), done.not_durable.empty(), std::nullopt};
  if (!done.not_durable.empty())
    reply.warning = done.not_durable + " (it may be lost if the host loses power now)";
  return ok_reply(req.id, reply);
}

void AcquisitionDaemon::capture_worker() {
  for (;;) {
    std::optional<CaptureJob> job;
    bool reload_now = false;
    {
      std::unique_lock<std::mutex> lock(job_mutex_);
      job_cv_.wait(lock, [&] { return stopping_ || job_.has_value() || reload_requested_; });
      if (job_.has_value()) {
        job = std::move(job_);
        job_.reset();
        job_running_ = true;
      } else if (reload_requested_) {
        reload_requested_ = false;
        reload_now = true;
        job_running_ = true;
      } else {
        break;  // stopping and nothing in flight
      }
    }
    if (reload_now) {
      const json result = reload();
      if (result.contains("error")) spdlog::error("SIGHUP: {}", result["error"].get<std::string>());
    } else {
      json reply;
      try {
        switch (job->request.cmd) {
          case Command::kCaptureGlobal:
          case Command::kCaptureIntrinsic:
            reply = capture(job->request);
            break;
          case Command::kSetFeature:
            reply = set_feature(job->request);
            break;
          case Command::kDoctor:
            reply = doctor(job->request);
            break;
          default: {
            json body = reload();
            reply = body.contains("error") ? error_reply(job->request.id, body["error"].get<std::string>())
                                           : ok_reply(job->request.id, std::move(body));
          }
        }
      } catch (const std::exception& e) {
        reply = error_reply(job->request.id, std::string("internal error: ") + e.what());
      }
      // Free before replying: a client that sends its next capture on the reply must not be busy.
      {
        std::lock_guard<std::mutex> lock(job_mutex_);
        job_running_ = false;
        capturing_set_ = 0;
      }
      if (job->automatic) {
        announce_auto_capture(*job, reply);
      } else {
        server_->send(job->client, to_line(reply));
      }
      continue;
    }
    std::lock_guard<std::mutex> lock(job_mutex_);
    job_running_ = false;
    capturing_set_ = 0;
  }
  // Let the last replies reach their clients, then end the server loop.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (server_->pending_bytes() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  server_->stop();
}

}  // namespace rigcal
