#include "rigcal/app/preview_feed.h"

#include <stdexcept>

#include "rigcal/app/base64.h"

namespace rigcal::app {
namespace {

using nlohmann::json;

const json& member(const json& object, const char* key, const char* where) {
  const auto it = object.find(key);
  if (it == object.end()) throw std::invalid_argument(std::string(where) + ": missing \"" + key + "\"");
  return *it;
}

std::optional<cv::Point2f> point_or_null(const json& value, const char* key) {
  if (value.is_null()) return std::nullopt;
  if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number()) {
    throw std::invalid_argument(std::string("preview detection: \"") + key + "\" is not [x, y]");
  }
  return cv::Point2f(value[0].get<float>(), value[1].get<float>());
}

}  // namespace

PreviewFrame parse_preview_event(const json& event, std::string_view data) {
  PreviewFrame frame;
  frame.camera = member(event, "camera", "preview event").get<std::string>();
  const std::string where = "preview event of " + frame.camera;
  frame.seq = member(event, "seq", where.c_str()).get<std::uint64_t>();
  const int width = member(event, "width", where.c_str()).get<int>();
  const int height = member(event, "height", where.c_str()).get<int>();
  frame.scale = event.value("scale", 1.0);
  frame.timestamp_ns = event.value("timestamp_ns", std::int64_t{0});
  const std::string format = event.value("format", std::string("mono8"));
  if (format != "mono8") throw std::invalid_argument(where + ": format \"" + format + "\" is not mono8");
  if (width <= 0 || height <= 0) throw std::invalid_argument(where + ": empty image");
  const json& data_member = member(event, "data", where.c_str());
  if (data.empty()) data = data_member.get_ref<const std::string&>();
  frame.image = cv::Mat(height, width, CV_8UC1);
  const std::size_t expected = frame.image.total();
  const std::optional<std::size_t> got = base64_decode(data, frame.image.data, expected);
  if (!got) throw std::invalid_argument(where + ": \"data\" is not base64");
  if (*got != expected) {
    throw std::invalid_argument(where + ": " + std::to_string(*got) + " bytes for " + std::to_string(width) + "x" +
                                std::to_string(height));
  }

  const auto det_it = event.find("detection");
  if (det_it != event.end() && det_it->is_object()) {
    const json& d = *det_it;
    PreviewDetection det;
    det.found = d.value("found", false);
    det.reason = d.value("reason", std::string());
    det.expected = d.value("expected", 0);
    det.seq = d.value("seq", std::uint64_t{0});
    const auto corners = d.find("corners");
    if (corners != d.end() && corners->is_array()) {
      det.corners.reserve(corners->size());
      for (const json& c : *corners) {
        const auto p = point_or_null(c, "corners");
        if (p) det.corners.push_back(*p);
      }
    }
    if (d.contains("origin")) det.origin = point_or_null(d["origin"], "origin");
    if (d.contains("x_end")) det.x_end = point_or_null(d["x_end"], "x_end");
    frame.detection = std::move(det);
  }
  return frame;
}

void PreviewFeed::push(PreviewFrame frame) {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& e = entries_[frame.camera];
  e.slot.frame = std::move(frame);
  ++e.slot.generation;
  if (e.window_frames == 0) e.window_start = now;
  ++e.window_frames;
  const double seconds = std::chrono::duration<double>(now - e.window_start).count();
  if (seconds >= 2.0) {
    e.slot.fps = (e.window_frames - 1) / seconds;
    e.window_frames = 1;
    e.window_start = now;
  }
}

bool PreviewFeed::take_if_newer(const std::string& camera, std::uint64_t seen, Slot* out) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(camera);
  if (it == entries_.end() || it->second.slot.generation == seen) return false;
  *out = it->second.slot;
  return true;
}

double PreviewFeed::fps(const std::string& camera) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(camera);
  return it == entries_.end() ? 0.0 : it->second.slot.fps;
}

int PreviewFeed::cameras_with_frames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(entries_.size());
}

std::string PreviewFeed::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void PreviewFeed::set_error(std::string error) {
  std::lock_guard<std::mutex> lock(mutex_);
  error_ = std::move(error);
}

}  // namespace rigcal::app
