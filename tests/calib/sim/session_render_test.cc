// A rendered session reads back through the session and calibration readers, is byte-identical
// for the same seed, and a rig that cannot be rendered leaves nothing behind.

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/sim/board_pose_sampler.h"
#include "rigcal/calib/sim/rig_generator.h"
#include "rigcal/calib/sim/sim_scenario.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/scratch_dir.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

class SessionRenderTest : public ::testing::Test {
 protected:
  void SetUp() override { save_rig_config((dir_ / "rig.yaml").string(), cfg_); }

  SimSessionOptions options(const std::string& out) const {
    SimSessionOptions o;
    o.rig_path = (dir_ / "rig.yaml").string();
    o.out_dir = (dir_ / out).string();
    o.global_sets = 2;
    o.intrinsic_sets = 1;
    o.seed = 42;
    return o;
  }

  RigConfig cfg_ = test::sim_test_rig({Side::kFront, Side::kBack});
  const test::ScratchDir scratch_{"session-render"};
  const fs::path dir_ = scratch_.path();
};

TEST_F(SessionRenderTest, SessionReadsBackWithItsTruth) {
  const CalibrationResult rendered = render_session(options("s"));
  const std::string session = (dir_ / "s").string();
  const SessionInfo info = load_session_info(session);
  EXPECT_EQ(info.rig.cameras.size(), 2u);
  EXPECT_EQ(info.rig.master, "cam1");
  const std::vector<int> ids = list_set_ids(session);
  ASSERT_EQ(ids, (std::vector<int>{1, 2, 3, 4}));
  for (int id : ids) {
    const SetRecord set = load_set_record((fs::path(session) / "sets" / set_dir_name(id)).string());
    const bool global = id <= 2;
    EXPECT_EQ(set.kind, global ? SetKind::kGlobal : SetKind::kIntrinsic) << id;
    EXPECT_EQ(set.camera, global ? "" : (id == 3 ? "cam1" : "cam2")) << id;
    ASSERT_EQ(set.frames.size(), global ? 2u : 1u) << id;
    for (const FrameRecord& f : set.frames) {
      const cv::Mat img =
          cv::imread((fs::path(session) / "sets" / set_dir_name(id) / f.file).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(img.empty()) << f.file;
      EXPECT_EQ(img.type(), CV_8UC1);
      EXPECT_EQ(img.cols, 640);
      EXPECT_EQ(img.rows, 512);
      EXPECT_EQ(f.pixel_format, "Mono8");
    }
  }
  const CalibrationResult truth = load_calibration((fs::path(session) / "truth.yaml").string());
  EXPECT_EQ(truth.master, "cam1");
  EXPECT_EQ(truth.thickness_mm.value, 4);
  EXPECT_EQ(truth.refractive_index.value, 1.5);
  ASSERT_EQ(truth.cameras.size(), 2u);
  EXPECT_EQ(truth.cameras[1].side, Side::kBack);
  ASSERT_EQ(truth.sets.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(truth.sets[k].id, ids[k]);
    EXPECT_TRUE(truth.sets[k].board_R.isApprox(rendered.sets[k].board_R, 1e-12));
  }
  // The truth's poses are what the cameras saw: a back camera sits beyond the glass in every
  // global set, and in its intrinsic set the print faces it.
  const SimRig rig = sim_rig_from_truth(cfg_, truth);
  for (std::size_t k = 0; k < 4; ++k) {
    const Pose board{truth.sets[k].board_R, truth.sets[k].board_t_mm};
    const double z = camera_centre_in_board(rig.cameras[1], board).z();
    if (k == 3) {
      EXPECT_LT(z, 0);
    } else if (k < 2) {
      EXPECT_GT(z, 4);
    }
  }
}

TEST_F(SessionRenderTest, SameSeedSameBytesOtherSeedOtherImages) {
  render_session(options("a"));
  render_session(options("b"));
  SimSessionOptions other = options("c");
  other.seed = 43;
  other.bayer = true;
  render_session(other);
  for (const char* file : {"sets/000001/cam1.png", "sets/000002/cam2.png", "sets/000004/cam2.png"}) {
    EXPECT_EQ(read_file((dir_ / "a" / file).string()), read_file((dir_ / "b" / file).string())) << file;
    EXPECT_NE(read_file((dir_ / "a" / file).string()), read_file((dir_ / "c" / file).string())) << file;
  }
  const SetRecord bayer = load_set_record((dir_ / "c" / "sets" / "000001").string());
  EXPECT_EQ(bayer.frames[0].pixel_format, "BayerRG8");
  EXPECT_EQ(bayer.frames[0].bayer_pattern, "RGGB");
}

TEST_F(SessionRenderTest, CameraPointingAwayIsNamedAndNothingIsWritten) {
  const SimRig rig = generate_sim_rig(cfg_, 5);
  CalibrationResult truth = sim_rig_to_calibration(rig, {1}, {rig.rest_master_from_board});
  // cam2 turned half round about its y axis: it looks away from the board.
  truth.cameras[1].R =
      Eigen::AngleAxisd(3.14159265358979323846, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      rig.cameras[1].camera_from_master.R;
  save_calibration((dir_ / "away.yaml").string(), truth);
  SimSessionOptions o = options("away");
  o.truth_in = (dir_ / "away.yaml").string();
  try {
    render_session(o);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera cam2 cannot see the board"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "away"));
}

TEST_F(SessionRenderTest, ExistingSessionIsNotOverwritten) {
  fs::create_directories(dir_ / "used" / "sets");
  EXPECT_THROW(render_session(options("used")), std::invalid_argument);
}

// Every rig file the project ships renders for every seed: the sets of the default session
// (20 global + 15 intrinsic per camera) can be planned at the rig's own image size, and a session
// renders end to end (few sets, the images at an eighth of the size to keep it fast).
TEST_F(SessionRenderTest, EveryShippedRigRendersForSeeds1To20) {
  int rigs = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(RIGCAL_SOURCE_DIR) / "config")) {
    if (entry.path().extension() != ".yaml") continue;
    ++rigs;
    const RigConfig rig = load_rig_config(entry.path().string());
    RigConfig small = rig;
    for (CameraConfig& cam : small.cameras) {
      cam.width /= 8;
      cam.height /= 8;
    }
    const std::string name = entry.path().stem().string();
    save_rig_config((dir_ / (name + ".yaml")).string(), small);
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const std::string what = name + " seed " + std::to_string(seed);
      EXPECT_NO_THROW(plan_session(generate_sim_rig(rig, seed), 20, 15, seed)) << what;
      SimSessionOptions o;
      o.rig_path = (dir_ / (name + ".yaml")).string();
      o.out_dir = (dir_ / (name + "-" + std::to_string(seed))).string();
      o.global_sets = 1;
      o.intrinsic_sets = 1;
      o.seed = seed;
      o.threads = 1;
      EXPECT_NO_THROW(render_session(o)) << what;
      fs::remove_all(o.out_dir);
    }
  }
  EXPECT_GE(rigs, 3);
}

// The linear-array scenario: cameras on a straight rail at the given spacing, global sets only,
// every camera sees every position whole but the sparse one, which sees 3.
TEST_F(SessionRenderTest, LinearArrayScenarioLaysTheCamerasOnARail) {
  const RigConfig rig =
      load_rig_config((fs::path(RIGCAL_SOURCE_DIR) / "config" / "linear-array.yaml").string());
  const SimScenario sc = linear_array_scenario(rig, 7);
  ASSERT_EQ(sc.rig.cameras.size(), 20u);
  ASSERT_EQ(sc.sets.size(), 5u);
  std::vector<Eigen::Vector3d> centres;
  for (const SimCamera& cam : sc.rig.cameras) centres.push_back(cam.camera_from_master.inverse().t);
  const Eigen::Vector3d dir = (centres.back() - centres.front()).normalized();
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const Eigen::Vector3d off = centres[k] - centres.front();
    EXPECT_LT((off - off.dot(dir) * dir).norm(), 1e-9) << k;
    if (k > 0) {
      EXPECT_NEAR((centres[k] - centres[k - 1]).norm(), 70, 1e-9) << k;
    }
    EXPECT_NEAR(sc.rig.cameras[k].intrinsics.p[kFx], 1050, 1050 * 0.021) << k;
  }
  int sparse_views = 0;
  for (std::size_t s = 0; s < sc.sets.size(); ++s) {
    for (int c = 0; c < 19; ++c) EXPECT_TRUE(sc.seen[s][static_cast<std::size_t>(c)]);
    sparse_views += sc.seen[s][19];
    for (int c = 0; c < 20; ++c) {
      const Side front = Side::kFront;
      EXPECT_TRUE(print_fully_visible(
          sc.rig, c,
          sc.rig.cameras[static_cast<std::size_t>(c)].camera_from_master * sc.sets[s].master_from_board, 10,
          65, &front))
          << "set " << s << " camera " << c;
    }
  }
  EXPECT_EQ(sparse_views, 3);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    EXPECT_NO_THROW(linear_array_scenario(rig, seed)) << "seed " << seed;
  }
}

}  // namespace
}  // namespace rigcal
