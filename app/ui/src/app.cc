#include "app.h"

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <optional>

#include <spdlog/spdlog.h>

#include "calibrate_panel.h"
#include "camera_tile.h"
#include "capture_panel.h"
#include "coverage_panel.h"
#include "doctor_panel.h"
#include "guidance_panel.h"
#include "rigcal/acquire/protocol_messages.h"
#include "rigcal/calib/formats/session.h"
#include "sets_panel.h"
#include "status_bar.h"

namespace rigcal::app {

using nlohmann::json;

App::App(AppOptions options, RigConfig rig)
    : options_(std::move(options)), rig_(std::move(rig)), feed_(std::make_shared<PreviewFeed>()) {
  if (options_.socket.empty()) options_.socket = rig_.daemon.socket;
  client_ = std::make_unique<ControlClient>(options_.socket);
  thresholds_.min_global_sets = rig_.quality.min_global_sets;
  thresholds_.min_intrinsic_views = rig_.quality.min_intrinsic_sets;
  for (const CameraConfig& c : rig_.cameras) views_[c.name];
  if (const int ci = rig_.camera_index(options_.intrinsic_camera); ci >= 0) {
    capture_.mode = CaptureMode::kIntrinsic;
    capture_.intrinsic_camera = ci;
  }
  std::vector<std::string> names;
  for (const CameraConfig& c : rig_.cameras) names.push_back(c.name);
  coverage_ = compute_coverage(names, analyses_, thresholds_);
}

App::~App() { client_->stop(); }

void App::start() {
  // Decoding a preview (base64 + copy) happens here on the client thread, not in the UI frame.
  std::shared_ptr<PreviewFeed> feed = feed_;
  UiQueue* ui = &ui_;
  client_->set_blob_member("data");
  client_->set_event_handler([feed, ui, this](const json& event, std::string&& blob) {
    const std::string kind = event.value("event", std::string());
    if (kind == "preview") {
      try {
        feed->push(parse_preview_event(event, blob));
      } catch (const std::exception& e) {
        feed->set_error(e.what());
      }
    } else if (kind == "sets") {
      ui->post([this] { sets_dirty_ = true; });
    } else if (kind == "camera") {
      ui->post([this] { last_status_ = {}; });
    } else if (kind == "guidance") {
      ui->post([this, g = event.value("guidance", json())] { take_guidance(g); });
    } else if (kind == "auto_capture") {
      ui->post([this, event] {
        try {
          announce(parse_auto_capture_event(event));
        } catch (const std::exception& e) {
          spdlog::warn("{}", e.what());
        }
      });
    }
  });
  client_->add_on_connect(
      json{{"cmd", "preview"}, {"max_fps", options_.preview_fps}, {"max_width", options_.preview_width}},
      [feed](const Reply& reply) {
        feed->set_error(reply.ok ? std::string() : "preview subscription refused: " + reply.error);
      });
  client_->start();
}

void App::capture(bool force) {
  if (capture_.in_flight) return;
  json command;
  if (capture_.mode == CaptureMode::kGlobal) {
    command = {{"cmd", "capture_global"}};
  } else {
    const int ci = std::clamp(capture_.intrinsic_camera, 0, static_cast<int>(rig_.cameras.size()) - 1);
    command = {{"cmd", "capture_intrinsic"}, {"camera", rig_.cameras[static_cast<std::size_t>(ci)].name}};
  }
  if (force) command["force"] = true;
  capture_.in_flight = true;
  capture_.forceable = false;
  ++capture_.requests;
  capture_.message = "capturing...";
  capture_.message_error = false;
  client_->request(command, [this](const Reply& reply) {
    ui_.post([this, reply] {
      capture_.in_flight = false;
      ++capture_.answered;
      if (reply.ok) {
        ++capture_.succeeded;
        try {
          const protocol::SetInfo set = protocol::read_capture_result(reply.body, "capture reply").set;
          capture_.message = "set " + std::to_string(set.id) + " (" + set.kind + ") captured, spread " +
                             std::to_string(set.spread_ms).substr(0, 4) + " ms";
          std::optional<double> motion;
          for (const protocol::SetFrame& f : set.frames) {
            if (f.motion_px) motion = std::max(motion.value_or(0), *f.motion_px);
          }
          if (motion) capture_.message += ", board motion " + std::to_string(*motion).substr(0, 4) + " px";
        } catch (const std::exception& e) {
          capture_.message = std::string("set captured (") + e.what() + ")";
        }
        capture_.message_error = false;
        sets_dirty_ = true;
      } else {
        capture_.message = reply.error;
        capture_.message_error = true;
        capture_.forceable = reply.body.value("forceable", false);
      }
      spdlog::info("capture: {}", capture_.message);
    });
  });
}

void App::set_feature(const std::string& camera, const std::string& feature, double value) {
  client_->request(json{{"cmd", "set_feature"}, {"camera", camera}, {"feature", feature}, {"value", value}},
                   [this, camera, feature](const Reply& reply) {
                     ui_.post([this, camera, feature, reply] {
                       CameraView& v = views_[camera];
                       v.feature_error = !reply.ok;
                       if (reply.ok) {
                         const double applied = reply.body.value("value", 0.0);
                         (feature == "exposure_us" ? v.exposure_us : v.gain_db) = static_cast<float>(applied);
                         v.feature_message = "";
                       } else {
                         v.feature_message = reply.error;
                       }
                     });
                   });
}

void App::request_delete(int set_id) {
  client_->request(json{{"cmd", "delete_set"}, {"set", set_id}}, [this, set_id](const Reply& reply) {
    ui_.post([this, set_id, reply] {
      delete_message_ = reply.ok ? "set " + std::to_string(set_id) + " moved to " +
                                       reply.body.value("moved_to", std::string("trash"))
                                 : reply.error;
      sets_dirty_ = true;
    });
  });
}

void App::calibrate() {
  if (status_.session.empty()) return;
  PipelineOptions options;
  options.session_dir = status_.session;
  options.force = true;
  // One core stays with the UI and the daemon.
  options.threads = 1;
  job_.start(std::move(options));
}

void App::run_doctor() {
  if (doctor_.in_flight) return;
  doctor_.in_flight = true;
  // The daemon lists devices (about a second) and takes a frame per camera.
  client_->request(json{{"cmd", "doctor"}}, [this](const Reply& reply) {
    ui_.post([this, reply] {
      doctor_.in_flight = false;
      const std::time_t now = std::time(nullptr);
      std::tm tm{};
      localtime_r(&now, &tm);
      char at[16];
      std::strftime(at, sizeof at, "%H:%M:%S", &tm);
      doctor_.made_at = at;
      if (!reply.ok) {
        doctor_.error = reply.error;
        return;
      }
      try {
        doctor_.result = parse_doctor(reply.body);
        doctor_.has_result = true;
        doctor_.error.clear();
        spdlog::info("doctor: {} errors, {} warnings", doctor_.result.errors, doctor_.result.warnings);
      } catch (const std::exception& e) {
        doctor_.error = e.what();
      }
    });
  });
}

void App::set_auto_capture(bool enabled) {
  if (auto_capture_.in_flight || rig_.cameras.empty()) return;
  json command = {{"cmd", "auto_capture"}, {"enabled", enabled}};
  if (capture_.mode == CaptureMode::kGlobal) {
    command["kind"] = "global";
  } else {
    const int ci = std::clamp(capture_.intrinsic_camera, 0, static_cast<int>(rig_.cameras.size()) - 1);
    command["kind"] = "intrinsic";
    command["camera"] = rig_.cameras[static_cast<std::size_t>(ci)].name;
  }
  auto_capture_.in_flight = true;
  client_->request(command, [this](const Reply& reply) {
    ui_.post([this, reply] {
      auto_capture_.in_flight = false;
      if (!reply.ok) {
        auto_capture_.error = reply.error;
        spdlog::warn("auto-capture: {}", reply.error);
        return;
      }
      auto_capture_.error.clear();
      const auto a = reply.body.find("auto_capture");
      if (a != reply.body.end()) take_auto_capture(*a);
      spdlog::info("auto-capture: {}", auto_capture_.status.enabled ? "on" : "off");
    });
  });
}

// The operator switching between global and intrinsic capture (or the camera) while auto-capture
// is on moves auto-capture along with it; the daemon's own state is left alone otherwise.
void App::follow_capture_mode() {
  const std::pair<CaptureMode, int> selection{capture_.mode, capture_.intrinsic_camera};
  if (!followed_selection_) followed_selection_ = selection;
  // While a toggle is in flight the change waits for the next frame.
  if (*followed_selection_ == selection || auto_capture_.in_flight) return;
  followed_selection_ = selection;
  if (auto_capture_.known && auto_capture_.status.enabled) set_auto_capture(true);
}

void App::take_guidance(const json& g) {
  if (g.is_null()) return;
  try {
    Guidance incoming = parse_guidance(g);
    guidance_.guidance =
        guidance_.received ? newer_guidance(guidance_.guidance, std::move(incoming)) : std::move(incoming);
    guidance_.received = true;
    guidance_.error.clear();
  } catch (const std::exception& e) {
    if (guidance_.error != e.what()) spdlog::warn("{}", e.what());
    guidance_.error = e.what();
  }
}

void App::take_auto_capture(const json& a) {
  if (a.is_null()) return;
  try {
    auto_capture_.status = parse_auto_capture(a);
    auto_capture_.known = true;
  } catch (const std::exception& e) {
    spdlog::warn("{}", e.what());
  }
}

void App::announce(const AutoCaptureEvent& event) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char at[16];
  std::strftime(at, sizeof at, "%H:%M:%S", &tm);
  ++auto_capture_.announcements;
  auto_capture_.announcement = std::string(at) + "  " + event.message;
  auto_capture_.announced_at = std::chrono::steady_clock::now();
  capture_.message = event.message;
  capture_.message_error = false;
  sets_dirty_ = true;
  last_status_ = {};
  spdlog::info("auto-capture: {}", event.message);
}

const PoseSuggestionView* App::suggestion() const {
  if (!guidance_.received || rig_.cameras.empty()) return nullptr;
  const int ci = std::clamp(capture_.intrinsic_camera, 0, static_cast<int>(rig_.cameras.size()) - 1);
  return shown_suggestion(guidance_.guidance, capture_.mode == CaptureMode::kIntrinsic,
                          rig_.cameras[static_cast<std::size_t>(ci)].name);
}

bool App::guidance_settled() const {
  return guidance_.received && guidance_.guidance.state != GuidanceState::kSolving;
}

bool App::all_previews_arrived() const {
  return std::all_of(rig_.cameras.begin(), rig_.cameras.end(), [&](const CameraConfig& c) {
    const auto it = views_.find(c.name);
    return it != views_.end() && it->second.has_frame && it->second.slot.frame.detection.has_value();
  });
}

bool App::sets_settled() const {
  return !capture_.in_flight && !sets_dirty_ && !sets_in_flight_ && analyzer_.pending() == 0 &&
         analyzer_.generation() == analyses_generation_;
}

void App::poll_status() {
  if (client_->connects() != seen_connects_) {
    seen_connects_ = client_->connects();
    guidance_ = {};  // a restarted daemon counts its updates from 1 again
    sets_dirty_ = true;
    last_status_ = {};
  }
  if (!client_->connected()) return;
  const auto now = std::chrono::steady_clock::now();
  // The auto-capture state (moving / still / ...) changes within a second: follow it closer.
  const double period =
      auto_capture_.status.enabled ? std::min(options_.status_period_s, 0.25) : options_.status_period_s;
  if (!status_in_flight_ && now - last_status_ >= std::chrono::duration<double>(period)) {
    status_in_flight_ = true;
    last_status_ = now;
    client_->request(json{{"cmd", "status"}}, [this](const Reply& reply) {
      ui_.post([this, reply] {
        status_in_flight_ = false;
        if (!reply.ok) return;
        try {
          DaemonStatus s = parse_status(reply.body);
          if (s.session != status_.session && !s.session.empty()) {
            RigConfig session_rig = rig_;
            try {
              session_rig = load_session_info(s.session).rig;
            } catch (const std::exception& e) {
              spdlog::warn("{}: using {} for the set analysis", e.what(), options_.rig_path);
            }
            analyzer_.set_session(s.session, session_rig);
            sets_dirty_ = true;
          }
          if (s.sets != status_.sets) sets_dirty_ = true;
          status_ = std::move(s);
          if (const auto g = reply.body.find("guidance"); g != reply.body.end()) take_guidance(*g);
          if (const auto a = reply.body.find("auto_capture"); a != reply.body.end()) take_auto_capture(*a);
          for (const CameraState& c : status_.cameras) {
            CameraView& v = views_[c.name];
            if (!v.controls_synced && c.connected) {
              v.exposure_us = static_cast<float>(c.exposure_us);
              v.gain_db = static_cast<float>(c.gain_db);
              v.controls_synced = true;
            }
          }
        } catch (const std::exception& e) {
          spdlog::warn("{}", e.what());
        }
      });
    });
  }
  if (sets_dirty_ && !sets_in_flight_) {
    sets_dirty_ = false;
    sets_in_flight_ = true;
    fetch_sets(0, std::make_shared<std::vector<SetSummary>>());
  }
}

// list_sets is paged (docs/protocol.md): ask for the next page until every set is in.
void App::fetch_sets(std::size_t offset, std::shared_ptr<std::vector<SetSummary>> sets) {
  client_->request(json{{"cmd", "list_sets"}, {"offset", offset}}, [this, offset, sets](const Reply& reply) {
    ui_.post([this, offset, sets, reply] {
      if (!reply.ok) {
        sets_in_flight_ = false;
        return;
      }
      try {
        const std::vector<SetSummary> page = parse_list_sets(reply.body);
        sets->insert(sets->end(), page.begin(), page.end());
        if (!page.empty() && sets->size() < reply.body.value("total", std::size_t{0})) {
          fetch_sets(offset + page.size(), sets);
          return;
        }
        sets_ = std::move(*sets);
        std::vector<int> ids;
        for (const SetSummary& s : sets_) ids.push_back(s.id);
        analyzer_.sync(ids);
      } catch (const std::exception& e) {
        spdlog::warn("{}", e.what());
      }
      sets_in_flight_ = false;
    });
  });
}

void App::take_over_previews() {
  for (const CameraConfig& c : rig_.cameras) {
    CameraView& v = views_[c.name];
    PreviewFeed::Slot slot;
    if (!feed_->take_if_newer(c.name, v.slot.generation, &slot)) continue;
    textures_.upload(c.name, slot.frame.image);
    v.slot = std::move(slot);
    v.has_frame = true;
  }
}

void App::take_over_analyses() {
  const std::uint64_t generation = analyzer_.generation();
  if (generation == analyses_generation_) return;
  analyses_generation_ = generation;
  for (const auto& [id, a] : analyses_) {
    for (const FrameAnalysis& f : a.frames) textures_.erase("set:" + std::to_string(id) + ":" + f.camera);
  }
  analyses_ = analyzer_.results();
  for (const auto& [id, a] : analyses_) {
    for (const FrameAnalysis& f : a.frames) {
      if (!f.thumbnail.empty()) textures_.upload("set:" + std::to_string(id) + ":" + f.camera, f.thumbnail);
    }
  }
  std::vector<std::string> names;
  for (const CameraConfig& c : rig_.cameras) names.push_back(c.name);
  coverage_ = compute_coverage(names, analyses_, thresholds_);
}

void App::take_over_calibration() {
  const CalibrationJob::State before = calibration_.state;
  calibration_ = job_.snapshot();
  if (calibration_.state == CalibrationJob::State::kDone && before != CalibrationJob::State::kDone) {
    residuals_stale_ = true;
  }
  if (residuals_stale_ && calibration_.result) {
    residuals_ = residuals_by_camera(calibration_.result->calibration, calibration_.result->residuals);
    residuals_stale_ = false;
  }
}

void App::frame() {
  ui_.run_pending();
  poll_status();
  take_over_previews();
  take_over_analyses();
  take_over_calibration();
  follow_capture_mode();

  const ImGuiIO& io = ImGui::GetIO();
  if (!io.WantTextInput && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space), false) &&
      !ImGui::IsPopupOpen("", ImGuiPopupFlags_AnyPopupId)) {
    capture();
  }

  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(vp->WorkPos);
  ImGui::SetNextWindowSize(vp->WorkSize);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowRounding, 0.0f);
  // No background: the whole-window fill would blend over every pixel each frame, which software
  // OpenGL pays for; the frame is cleared to the same colour instead (main.cc).
  ImGui::Begin("rigcal", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                   ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoBringToFrontOnFocus |
                   ImGuiWindowFlags_NoBackground);
  const float status_h = ImGui::GetFrameHeightWithSpacing() * 2.2f;
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float body_h = avail.y - status_h;
  const float tiles_w = std::floor(avail.x * 0.62f);

  ImGui::BeginChild("tiles", ImVec2(tiles_w, body_h), false);
  draw_camera_tiles(*this);
  ImGui::EndChild();
  ImGui::SameLine();
  ImGui::BeginChild("side", ImVec2(0, body_h), false);
  draw_capture_panel(*this);
  ImGui::Separator();
  const auto tab_flags = [&](const char* name) {
    return !tab_applied_ && options_.initial_tab == name ? ImGuiTabItemFlags_SetSelected
                                                         : ImGuiTabItemFlags_None;
  };
  if (ImGui::BeginTabBar("panels")) {
    if (ImGui::BeginTabItem("Guidance", nullptr, tab_flags("guidance"))) {
      draw_guidance_panel(*this);
      ImGui::EndTabItem();
    }
    if (ImGui::BeginTabItem("Sets", nullptr, tab_flags("sets"))) {
      draw_sets_panel(*this);
      ImGui::EndTabItem();
    }
    if (ImGui::BeginTabItem("Coverage", nullptr, tab_flags("coverage"))) {
      draw_coverage_panel(*this);
      ImGui::EndTabItem();
    }
    if (ImGui::BeginTabItem("Calibrate", nullptr, tab_flags("calibrate"))) {
      draw_calibrate_panel(*this);
      ImGui::EndTabItem();
    }
    if (ImGui::BeginTabItem("Doctor", nullptr, tab_flags("doctor"))) {
      draw_doctor_panel(*this);
      ImGui::EndTabItem();
    }
    ImGui::EndTabBar();
    tab_applied_ = true;
  }
  ImGui::EndChild();
  draw_status_bar(*this);
  ImGui::End();
  ImGui::PopStyleVar();

  const auto now = std::chrono::steady_clock::now();
  if (fps_window_frames_ == 0) fps_window_start_ = now;
  ++fps_window_frames_;
  const double seconds = std::chrono::duration<double>(now - fps_window_start_).count();
  if (seconds >= 1.0) {
    ui_fps_ = (fps_window_frames_ - 1) / seconds;
    fps_window_frames_ = 1;
    fps_window_start_ = now;
  }
}

}  // namespace rigcal::app
