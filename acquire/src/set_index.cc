#include "rigcal/acquire/set_index.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rigcal {

using nlohmann::json;

namespace {

// A quality field that JSON wrote as null (a NaN the detector returned) stays null.
bool number_or_null(const json& q, const char* key, double* out) {
  const auto it = q.find(key);
  if (it == q.end()) return false;
  if (it->is_null()) {
    *out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (!it->is_number()) return false;
  *out = it->get<double>();
  return true;
}

bool integer(const json& q, const char* key, std::int32_t* out) {
  const auto it = q.find(key);
  if (it == q.end() || !it->is_number_integer()) return false;
  *out = it->get<std::int32_t>();
  return true;
}

}  // namespace

SetIndex::Text SetIndex::intern(std::string_view value) {
  const std::string key(value);
  if (auto it = text_ids_.find(key); it != text_ids_.end()) return it->second;
  const Text t = static_cast<Text>(texts_.size());
  texts_.push_back(key);
  text_ids_.emplace(key, t);
  return t;
}

std::vector<SetIndex::SetEntry>::iterator SetIndex::find(int id) {
  auto it =
      std::lower_bound(sets_.begin(), sets_.end(), id, [](const SetEntry& s, int v) { return s.id < v; });
  return it != sets_.end() && it->id == id ? it : sets_.end();
}

std::vector<SetIndex::SetEntry>::const_iterator SetIndex::find(int id) const {
  auto it =
      std::lower_bound(sets_.begin(), sets_.end(), id, [](const SetEntry& s, int v) { return s.id < v; });
  return it != sets_.end() && it->id == id ? it : sets_.end();
}

void SetIndex::apply_quality(SetEntry& set, const json& quality) {
  for (FrameEntry& f : set.frames) {
    f.quality_known = false;
    if (!quality.is_object()) continue;
    const auto it = quality.find(text(f.camera));
    if (it == quality.end() || !it->is_object()) continue;
    const json& q = *it;
    const auto found = q.find("found");
    const auto reason = q.find("reason");
    if (found == q.end() || !found->is_boolean() || reason == q.end() || !reason->is_string()) continue;
    if (!integer(q, "corners", &f.corners) || !integer(q, "expected", &f.expected) ||
        !number_or_null(q, "sharpness_px", &f.sharpness_px) || !number_or_null(q, "tilt_deg", &f.tilt_deg)) {
      continue;
    }
    f.found = found->get<bool>();
    f.reason = intern(reason->get_ref<const std::string&>());
    f.quality_known = true;
  }
}

void SetIndex::put(const SetRecord& set, const json& quality) {
  SetEntry entry;
  entry.id = set.id;
  entry.kind = set.kind;
  entry.camera = intern(set.camera);
  entry.spread_ms = set.spread_ms;
  entry.created = set.created;
  entry.frames.reserve(set.frames.size());
  for (const FrameRecord& f : set.frames) {
    FrameEntry e;
    e.camera = intern(f.camera);
    e.file = intern(f.file);
    e.status = intern(f.status);
    if (f.motion_px) e.motion_px = static_cast<float>(*f.motion_px);
    entry.frames.push_back(e);
  }
  apply_quality(entry, quality);
  // Sets arrive in id order (capture, the session read at start): appending is the usual case.
  if (sets_.empty() || sets_.back().id < set.id) {
    sets_.push_back(std::move(entry));
    return;
  }
  auto it =
      std::lower_bound(sets_.begin(), sets_.end(), set.id, [](const SetEntry& s, int v) { return s.id < v; });
  if (it != sets_.end() && it->id == set.id) {
    *it = std::move(entry);
  } else {
    sets_.insert(it, std::move(entry));
  }
}

void SetIndex::set_quality(int id, const json& quality) {
  if (auto it = find(id); it != sets_.end()) apply_quality(*it, quality);
}

bool SetIndex::erase(int id) {
  auto it = find(id);
  if (it == sets_.end()) return false;
  sets_.erase(it);
  return true;
}

bool SetIndex::contains(int id) const { return find(id) != sets_.end(); }

int SetIndex::first_id() const { return sets_.front().id; }
int SetIndex::last_id() const { return sets_.back().id; }

protocol::SetInfo SetIndex::info(const SetEntry& set) const {
  protocol::SetInfo out;
  out.id = set.id;
  out.kind = to_string(set.kind);
  out.camera = text(set.camera);
  out.created = set.created;
  out.spread_ms = set.spread_ms;
  out.frames.reserve(set.frames.size());
  for (const FrameEntry& f : set.frames) {
    protocol::SetFrame frame{text(f.camera), text(f.file), text(f.status), std::nullopt, std::nullopt};
    // Rounded as set.yaml has it, not as the float kept here.
    if (f.motion_px >= 0) frame.motion_px = std::round(static_cast<double>(f.motion_px) * 1000) / 1000;
    if (f.quality_known) {
      frame.quality =
          protocol::FrameQuality{f.found,    text(f.reason), static_cast<std::uint64_t>(f.corners),
                                 f.expected, f.sharpness_px, f.tilt_deg};
    }
    out.frames.push_back(std::move(frame));
  }
  return out;
}

std::optional<protocol::SetInfo> SetIndex::entry(int id) const {
  const auto it = find(id);
  if (it == sets_.end()) return std::nullopt;
  return info(*it);
}

std::vector<protocol::SetInfo> SetIndex::page(std::size_t offset, std::size_t limit) const {
  std::vector<protocol::SetInfo> out;
  for (std::size_t k = offset; k < sets_.size() && k - offset < limit; ++k) out.push_back(info(sets_[k]));
  return out;
}

}  // namespace rigcal
