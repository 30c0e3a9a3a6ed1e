// camera_matching: the one rule by which two calibrations of a rig are paired camera by camera.
#include "rigcal/calib/pipeline/camera_matching.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace rigcal {
namespace {

CalibrationResult cameras(const std::string& master, const std::vector<std::string>& names) {
  CalibrationResult c;
  c.master = master;
  for (const std::string& n : names) {
    CameraCalibration cam;
    cam.name = n;
    c.cameras.push_back(cam);
  }
  return c;
}

TEST(CameraMatching, FindsACameraByNameOrNone) {
  const CalibrationResult c = cameras("a", {"a", "b", "c"});
  ASSERT_NE(find_camera(c, "b"), nullptr);
  EXPECT_EQ(find_camera(c, "b"), &c.cameras[1]);
  EXPECT_EQ(find_camera(c, "d"), nullptr);
  EXPECT_EQ(find_camera(c, ""), nullptr);
}

TEST(CameraMatching, PairsByNameInTheFirstCalibrationsOrder) {
  const CalibrationResult a = cameras("m", {"m", "x", "y"});
  const CalibrationResult b = cameras("m", {"y", "extra", "m", "x"});
  const std::vector<MatchedCamera> pairs = match_cameras(a, b, "the other");
  ASSERT_EQ(pairs.size(), 3u);  // b's extra camera is left out
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(pairs[k].a, &a.cameras[k]);
    EXPECT_EQ(pairs[k].b->name, a.cameras[k].name);
  }
  EXPECT_EQ(pairs[0].b, &b.cameras[2]);
  EXPECT_EQ(pairs[1].b, &b.cameras[3]);
  EXPECT_EQ(pairs[2].b, &b.cameras[0]);
}

std::string refusal(const CalibrationResult& a, const CalibrationResult& b) {
  try {
    match_cameras(a, b, "the truth");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CameraMatching, RefusesAnotherMasterOrAMissingCameraNamingIt) {
  EXPECT_EQ(refusal(cameras("m", {"m", "x"}), cameras("x", {"m", "x"})),
            "the master camera is m, the truth's x");
  EXPECT_EQ(refusal(cameras("m", {"m", "x"}), cameras("m", {"m", "z"})), "camera x is not in the truth");
}

}  // namespace
}  // namespace rigcal
