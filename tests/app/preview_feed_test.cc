// Preview events as docs/protocol.md defines them: base64 pixels, detection with corners in id
// order, malformed events rejected with the member named.

#include "rigcal/app/preview_feed.h"

#include <gtest/gtest.h>

namespace {

using nlohmann::json;

json event_2x3() {
  // Pixels 0..5 -> "AAECAwQF".
  return json{{"event", "preview"},
              {"camera", "cam1"},
              {"seq", 42},
              {"width", 3},
              {"height", 2},
              {"scale", 4.0},
              {"format", "mono8"},
              {"timestamp_ns", 5},
              {"data", "AAECAwQF"},
              {"detection",
               {{"found", true},
                {"reason", ""},
                {"seq", 40},
                {"corners", {{1.0, 2.0}, {3.5, 2.5}}},
                {"origin", {1.0, 2.0}},
                {"x_end", {3.5, 2.5}},
                {"expected", 2}}}};
}

TEST(PreviewFeed, ParsesAProtocolEvent) {
  const auto f = rigcal::app::parse_preview_event(event_2x3());
  EXPECT_EQ(f.camera, "cam1");
  EXPECT_EQ(f.seq, 42u);
  ASSERT_EQ(f.image.size(), cv::Size(3, 2));
  EXPECT_EQ(f.image.at<unsigned char>(1, 2), 5);
  EXPECT_DOUBLE_EQ(f.scale, 4.0);
  ASSERT_TRUE(f.detection);
  EXPECT_TRUE(f.detection->found);
  ASSERT_EQ(f.detection->corners.size(), 2u);
  EXPECT_FLOAT_EQ(f.detection->corners[1].x, 3.5f);
  ASSERT_TRUE(f.detection->origin);
  EXPECT_FLOAT_EQ(f.detection->origin->y, 2.0f);
}

TEST(PreviewFeed, NotFoundDetectionHasNullOriginAndAReason) {
  json e = event_2x3();
  e["detection"] = {
      {"found", false},    {"reason", "no board found"}, {"seq", 1},      {"corners", json::array()},
      {"origin", nullptr}, {"x_end", nullptr},           {"expected", 54}};
  const auto f = rigcal::app::parse_preview_event(e);
  ASSERT_TRUE(f.detection);
  EXPECT_FALSE(f.detection->found);
  EXPECT_EQ(f.detection->reason, "no board found");
  EXPECT_FALSE(f.detection->origin);
  e["detection"] = nullptr;  // before the first detection
  EXPECT_FALSE(rigcal::app::parse_preview_event(e).detection);
}

TEST(PreviewFeed, RejectsMalformedEventsNamingTheProblem) {
  json e = event_2x3();
  e["data"] = "AAECAw==";  // 4 bytes for 3x2
  try {
    rigcal::app::parse_preview_event(e);
    FAIL() << "accepted 4 bytes for 3x2";
  } catch (const std::invalid_argument& err) {
    EXPECT_NE(std::string(err.what()).find("4 bytes for 3x2"), std::string::npos) << err.what();
  }
  e = event_2x3();
  e.erase("width");
  EXPECT_THROW(rigcal::app::parse_preview_event(e), std::invalid_argument);
}

TEST(PreviewFeed, KeepsTheLatestFramePerCamera) {
  rigcal::app::PreviewFeed feed;
  auto f = rigcal::app::parse_preview_event(event_2x3());
  feed.push(f);
  f.seq = 43;
  feed.push(f);
  rigcal::app::PreviewFeed::Slot slot;
  ASSERT_TRUE(feed.take_if_newer("cam1", 0, &slot));
  EXPECT_EQ(slot.frame.seq, 43u);
  EXPECT_FALSE(feed.take_if_newer("cam1", slot.generation, &slot));
  EXPECT_FALSE(feed.take_if_newer("cam2", 0, &slot));
}

}  // namespace
