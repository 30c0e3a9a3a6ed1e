// The corner cache: a rerun skips detection, any change to the bytes, the board, the side or the
// options misses, corrupt entries are misses, writes leave no temporaries.

#include "rigcal/calib/detect/corner_cache.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "support/checkerboard_render.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

class CornerCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    view_ = test::render_view(test::easy_9x6_view());
    image_ = (dir_ / "view.png").string();
    ASSERT_TRUE(cv::imwrite(image_, test::to_mono8(view_.image)));
    opt_.cols = 9;
    opt_.rows = 6;
  }

  const test::ScratchDir scratch_{"corner-cache"};
  const fs::path dir_ = scratch_.path();
  test::RenderedView view_;
  std::string image_;
  DetectorOptions opt_;
};

TEST_F(CornerCacheTest, RerunIsServedFromTheCacheWithIdenticalCorners) {
  const CornerCache cache((dir_ / "cache").string());
  bool readable = false;
  const BoardDetection first = detect_board_in_file(image_, opt_, "", &cache, &readable);
  ASSERT_TRUE(readable);
  ASSERT_TRUE(first.found) << first.reason;
  EXPECT_EQ(first.method.rfind("cached", 0), std::string::npos);
  const BoardDetection second = detect_board_in_file(image_, opt_, "", &cache);
  EXPECT_EQ(second.method, "cached " + first.method);
  EXPECT_EQ(second.corners, first.corners);  // bit-identical floats
  EXPECT_EQ(second.sharpness, first.sharpness);
  EXPECT_EQ(second.luminance, first.luminance);
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "cache")) {
    ++entries;
    EXPECT_EQ(e.path().extension(), ".json") << e.path();  // no temporaries left behind
  }
  EXPECT_EQ(entries, 1u);
}

TEST_F(CornerCacheTest, KeyDependsOnContentBoardSideAndOptionsNotOnThePath) {
  const std::string bytes = load_image(image_).bytes;
  const std::string k = corner_cache_key(bytes, opt_, "");
  std::string changed = bytes;
  changed[changed.size() / 2] ^= 1;
  EXPECT_NE(corner_cache_key(changed, opt_, ""), k);
  DetectorOptions o = opt_;
  o.side = Side::kBack;
  EXPECT_NE(corner_cache_key(bytes, o, ""), k);
  o = opt_;
  o.cols = 6;
  o.rows = 9;
  EXPECT_NE(corner_cache_key(bytes, o, ""), k);
  o = opt_;
  o.max_edge_width_px = 3;
  EXPECT_NE(corner_cache_key(bytes, o, ""), k);
  EXPECT_NE(corner_cache_key(bytes, opt_, "RGGB"), k);
  EXPECT_EQ(corner_cache_key(bytes, opt_, ""), k);

  const CornerCache cache((dir_ / "cache").string());
  detect_board_in_file(image_, opt_, "", &cache);
  const std::string copy = (dir_ / "copy.png").string();
  fs::copy_file(image_, copy);
  EXPECT_EQ(detect_board_in_file(copy, opt_, "", &cache).method.rfind("cached", 0), 0u);
  o = opt_;
  o.side = Side::kBack;
  const BoardDetection back = detect_board_in_file(image_, o, "", &cache);
  EXPECT_EQ(back.method.rfind("cached", 0), std::string::npos);
  // The same print seen as a back view is numbered mirrored: the cache must not hand out the
  // front view's ids.
  EXPECT_GT(cv::norm(back.corners[0] - view_.truth[0]), 10.0);
}

TEST_F(CornerCacheTest, CorruptEntryIsAMissAndIsRewritten) {
  const CornerCache cache((dir_ / "cache").string());
  const std::string key = corner_cache_key(load_image(image_).bytes, opt_, "");
  fs::create_directories(dir_ / "cache");
  std::ofstream(dir_ / "cache" / (key + ".json")) << "{\"key\": \"" << key << "\", \"found\": tr";
  EXPECT_FALSE(cache.lookup(key).has_value());
  const BoardDetection d = detect_board_in_file(image_, opt_, "", &cache);
  EXPECT_EQ(d.method.rfind("cached", 0), std::string::npos);
  ASSERT_TRUE(cache.lookup(key).has_value());
  EXPECT_EQ(cache.lookup(key)->corners, d.corners);
}

TEST_F(CornerCacheTest, UnreadableFilesAreReportedAndNotCached) {
  const CornerCache cache((dir_ / "cache").string());
  bool readable = true;
  const BoardDetection d = detect_board_in_file((dir_ / "missing.png").string(), opt_, "", &cache, &readable);
  EXPECT_FALSE(readable);
  EXPECT_FALSE(d.found);
  EXPECT_EQ(d.reason, "missing file");
  EXPECT_FALSE(fs::exists(dir_ / "cache"));
}

}  // namespace
}  // namespace rigcal
