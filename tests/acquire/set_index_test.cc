// The daemon's index of stored sets: list_sets entries exactly as the protocol writes them from
// set.yaml and the board checks, in id order and paged, at a few hundred bytes a set.

#include "rigcal/acquire/set_index.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "support/heap_bytes.h"

namespace rigcal {
namespace {

using nlohmann::json;

SetRecord record(int id, int cameras, SetKind kind = SetKind::kGlobal) {
  SetRecord s;
  s.id = id;
  s.kind = kind;
  s.spread_ms = 0.25 * id;
  s.created = "2026-12-16T08:" + std::to_string(10 + id % 50) + ":0" + std::to_string(id % 10) + "Z";
  for (int c = 0; c < cameras; ++c) {
    FrameRecord f;
    f.camera = "cam" + std::to_string(c);
    f.file = f.camera + ".png";
    f.status = c == 1 ? "missing_packets" : "success";
    if (c == 0) f.motion_px = 0.125 * id;  // the others' motion not known
    s.frames.push_back(f);
  }
  if (kind == SetKind::kIntrinsic) s.camera = s.frames.front().camera;
  return s;
}

json quality(bool found, const std::string& reason, int corners, double sharpness, double tilt) {
  return {{"found", found}, {"reason", reason},          {"corners", corners},
          {"expected", 54}, {"sharpness_px", sharpness}, {"tilt_deg", tilt}};
}

// The protocol's set object (docs/protocol.md, list_sets), written out from its parts.
// What list_sets would send of set `id` (null when the index does not have it), and of a page.
json entry(const SetIndex& index, int id) {
  const std::optional<protocol::SetInfo> set = index.entry(id);
  return set ? json(*set) : json(nullptr);
}
json page(const SetIndex& index, std::size_t offset, std::size_t limit) {
  return json(index.page(offset, limit));
}

json expected_entry(const SetRecord& s, const json& q) {
  json frames = json::array();
  for (const FrameRecord& f : s.frames) {
    frames.push_back({{"camera", f.camera},
                      {"file", f.file},
                      {"status", f.status},
                      {"motion_px", f.motion_px ? json(*f.motion_px) : json(nullptr)},
                      {"quality", q.is_object() && q.contains(f.camera) ? q[f.camera] : json(nullptr)}});
  }
  return {{"id", s.id},           {"kind", to_string(s.kind)}, {"camera", s.camera},
          {"created", s.created}, {"spread_ms", s.spread_ms},  {"frames", frames}};
}

TEST(SetIndex, EntriesAreTheProtocolsSetObjects) {
  SetIndex index;
  const SetRecord global = record(1, 3);
  const json q = {{"cam0", quality(true, "", 54, 1.75, 31.5)},
                  {"cam1", quality(false, "no 9x6 board found (absent, partly outside the image)", 0, 0, 0)}};
  index.put(global, q);
  const SetRecord intrinsic = record(2, 1, SetKind::kIntrinsic);
  index.put(intrinsic);
  // What reaches the client is the JSON text: compare that.
  EXPECT_EQ(entry(index, 1).dump(), expected_entry(global, q).dump());
  EXPECT_EQ(entry(index, 2).dump(), expected_entry(intrinsic, nullptr).dump());
  EXPECT_TRUE(entry(index, 3).is_null());
  EXPECT_EQ(page(index, 0, 10).dump(),
            json::array({expected_entry(global, q), expected_entry(intrinsic, nullptr)}).dump());
}

TEST(SetIndex, QualityRecordedLaterOverridesAndUnreadableQualityIsNull) {
  SetIndex index;
  const SetRecord s = record(7, 3);
  index.put(s);
  const json first = {{"cam0", quality(false, "blurred", 0, 4.5, 10)}};
  index.set_quality(7, first);
  EXPECT_EQ(entry(index, 7).dump(), expected_entry(s, first).dump());
  // The last line of quality.jsonl for an id wins; a NaN the detector gave was written as null.
  json last = {{"cam0", quality(true, "", 54, 1.5, 20)}, {"cam2", quality(true, "", 54, 0, 0)}};
  last["cam2"]["sharpness_px"] = nullptr;
  index.set_quality(7, last);
  EXPECT_EQ(entry(index, 7).dump(), expected_entry(s, last).dump());
  // Not of the protocol's form (a hand-edited or foreign file): unknown, not made up.
  index.set_quality(7, {{"cam0", {{"found", "yes"}}}, {"cam1", 3}, {"cam2", quality(true, "", 54, 0, 0)}});
  const json seven = entry(index, 7);
  EXPECT_TRUE(seven["frames"][0]["quality"].is_null());
  EXPECT_TRUE(seven["frames"][1]["quality"].is_null());
  EXPECT_EQ(seven["frames"][2]["quality"], quality(true, "", 54, 0, 0));
  // Quality of a set that is not there (deleted, in trash/) is ignored.
  index.set_quality(8, last);
  EXPECT_FALSE(index.contains(8));
  EXPECT_EQ(index.size(), 1u);
}

TEST(SetIndex, PagesInAscendingIdsWhateverTheOrderOfPuts) {
  SetIndex index;
  for (int id : {5, 1, 3, 2, 4, 9}) index.put(record(id, 2));
  index.put(record(3, 1));  // replaces
  ASSERT_EQ(index.size(), 6u);
  EXPECT_EQ(index.first_id(), 1);
  EXPECT_EQ(index.last_id(), 9);
  const json first = page(index, 2, 3);
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0]["id"], 3);
  EXPECT_EQ(first[0]["frames"].size(), 1u);
  EXPECT_EQ(first[1]["id"], 4);
  EXPECT_EQ(first[2]["id"], 5);
  EXPECT_EQ(index.page(5, 1000).size(), 1u);
  EXPECT_TRUE(index.page(6, 1000).empty());
  EXPECT_TRUE(index.page(100, 1).empty());
  EXPECT_TRUE(index.erase(4));
  EXPECT_FALSE(index.erase(4));
  EXPECT_FALSE(index.contains(4));
  EXPECT_EQ(page(index, 2, 3)[1]["id"], 5);
  EXPECT_EQ(index.page(0, 1000).size(), 5u);
}

TEST(SetIndex, ASetOfFourCamerasCostsAFewHundredBytes) {
  constexpr int kSets = 5000;
  const double before = test::heap_in_use_bytes();
  {
    SetIndex index;
    for (int id = 1; id <= kSets; ++id) {
      json q = json::object();
      for (int c = 0; c < 4; ++c) {
        // Varying numbers, and a reason per set that names its figure, as the detector's do.
        q["cam" + std::to_string(c)] =
            quality(id % 3 == 0, id % 3 ? "blurred: " + std::to_string(id % 97) + " px" : "",
                    54 * (id % 3 == 0), 0.01 * id, 0.003 * id);
      }
      index.put(record(id, 4), q);
    }
    const double per_set = (test::heap_in_use_bytes() - before) / kSets;
    std::printf("%.0f bytes a set of 4 frames with their board checks\n", per_set);
    // SetRecords and quality objects as JSON trees took ~4.5 kB a set; the index ~350 bytes
    // (plus the vector's spare capacity, up to half of it again).
    EXPECT_LT(per_set, 800.0);
    EXPECT_EQ(page(index, kSets - 1, 10)[0]["frames"][3]["quality"]["tilt_deg"], 0.003 * kSets);
  }
}

}  // namespace
}  // namespace rigcal
