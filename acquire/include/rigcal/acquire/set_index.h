#pragma once
// What list_sets shows of every stored set, kept by the daemon in a few hundred bytes a set:
// texts that repeat from set to set (camera and file names, frame statuses, the detector's
// reasons) are stored once and referred to by number, numbers are stored as numbers. A page is
// built from memory (the server loop answers list_sets without touching the disk), and a
// session of tens of thousands of sets costs a few MB, not the ~4.5 kB a set that SetRecords and
// the quality objects as JSON trees cost.
//
// Not thread-safe: the daemon guards it with its state mutex.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "rigcal/acquire/protocol_messages.h"
#include "rigcal/calib/formats/session.h"

namespace rigcal {

class SetIndex {
 public:
  // Adds set.id (or replaces it) with the board check of its frames: an object from camera name
  // to the quality object of the protocol (sighting_quality); a camera without one, or with one
  // not of that form, has "quality":null.
  void put(const SetRecord& set, const nlohmann::json& quality = nullptr);
  // The board check of a set already in the index (SESSION/quality.jsonl); other ids are ignored.
  void set_quality(int id, const nlohmann::json& quality);
  bool erase(int id);  // false when id is not in the index

  bool contains(int id) const;
  std::size_t size() const { return sets_.size(); }
  bool empty() const { return sets_.empty(); }
  int first_id() const;  // of a non-empty index
  int last_id() const;

  // The protocol's set object; none for an id not in the index.
  std::optional<protocol::SetInfo> entry(int id) const;
  // Sets offset .. offset+limit-1 in ascending id order (fewer at the end, none past it).
  std::vector<protocol::SetInfo> page(std::size_t offset, std::size_t limit) const;

 private:
  using Text = std::uint32_t;  // index into texts_
  struct FrameEntry {
    Text camera = 0, file = 0, status = 0, reason = 0;
    std::int32_t corners = 0, expected = 0;
    double sharpness_px = 0, tilt_deg = 0;
    bool quality_known = false, found = false;
    float motion_px = -1;  // negative: not known
  };
  struct SetEntry {
    int id = 0;
    SetKind kind = SetKind::kGlobal;
    Text camera = 0;
    double spread_ms = 0;
    std::string created;  // unique per set (seconds): not worth interning
    std::vector<FrameEntry> frames;
  };

  Text intern(std::string_view text);
  const std::string& text(Text t) const { return texts_[t]; }
  void apply_quality(SetEntry& set, const nlohmann::json& quality);
  protocol::SetInfo info(const SetEntry& set) const;
  std::vector<SetEntry>::iterator find(int id);
  std::vector<SetEntry>::const_iterator find(int id) const;

  std::vector<SetEntry> sets_;  // ascending ids
  std::vector<std::string> texts_;
  std::unordered_map<std::string, Text> text_ids_;
};

}  // namespace rigcal
