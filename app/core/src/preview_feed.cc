#include "rigcal/app/preview_feed.h"

#include <stdexcept>

#include "rigcal/acquire/base64.h"
#include "rigcal/acquire/protocol_fields.h"
#include "rigcal/acquire/protocol_messages.h"

namespace rigcal::app {
namespace {

using nlohmann::json;

cv::Point2f point(const std::array<double, 2>& p) {
  return {static_cast<float>(p[0]), static_cast<float>(p[1])};
}

}  // namespace

PreviewFrame parse_preview_event(const json& event, std::string_view data) {
  PreviewFrame frame;
  protocol::require_object(event, "preview event");
  frame.camera = protocol::text(event, "camera", "preview event");
  if (frame.camera.empty()) protocol::fail("preview event.camera", "missing");
  const std::string where = "preview event of " + frame.camera;
  for (const char* key : {"seq", "width", "height", "data"}) {
    if (!protocol::find(event, key)) protocol::fail(protocol::member(where, key), "missing");
  }
  frame.seq = protocol::counter(event, "seq", where);
  const int width = protocol::count(event, "width", where);
  const int height = protocol::count(event, "height", where);
  frame.scale = protocol::number(event, "scale", where, 1.0);
  frame.timestamp_ns = protocol::integer(event, "timestamp_ns", where);
  const std::string format = protocol::text(event, "format", where);
  if (!format.empty() && format != "mono8")
    throw std::invalid_argument(where + ": format \"" + format + "\" is not mono8");
  if (width <= 0 || height <= 0) throw std::invalid_argument(where + ": empty image");
  // The pixels are read in place: a copy of ~0.5 MB of text per frame is what the client avoids.
  const json& data_member = event["data"];
  if (!data_member.is_string()) protocol::fail(protocol::member(where, "data"), "expected a string");
  if (data.empty()) data = data_member.get_ref<const std::string&>();
  frame.image = cv::Mat(height, width, CV_8UC1);
  const std::size_t expected = frame.image.total();
  std::size_t got = 0;
  try {
    got = base64_decode_into(data, frame.image.data, expected);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument(where + ": \"data\" is not base64");
  }
  if (got != expected) {
    throw std::invalid_argument(where + ": " + std::to_string(got) + " bytes for " + std::to_string(width) +
                                "x" + std::to_string(height));
  }

  if (const json* d = protocol::find(event, "detection"); d && !d->is_null()) {
    const protocol::PreviewDetection m =
        protocol::read_preview_detection(*d, protocol::member(where, "detection"));
    PreviewDetection det;
    det.found = m.found;
    det.reason = m.reason;
    det.expected = m.expected;
    det.seq = m.seq;
    det.corners.reserve(m.corners.size());
    for (const auto& c : m.corners) det.corners.push_back(point(c));
    if (m.origin) det.origin = point(*m.origin);
    if (m.x_end) det.x_end = point(*m.x_end);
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

std::string PreviewFeed::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

void PreviewFeed::set_error(std::string error) {
  std::lock_guard<std::mutex> lock(mutex_);
  error_ = std::move(error);
}

}  // namespace rigcal::app
