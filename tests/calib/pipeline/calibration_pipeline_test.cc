#include "rigcal/calib/pipeline/calibration_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/formats/session_writer.h"
#include "rigcal/calib/formats/sha256.h"
#include "rigcal/calib/measure/validation_3d.h"
#include "rigcal/calib/pipeline/camera_matching.h"
#include "support/report_page.h"
#include "support/scratch_dir.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

const char* kBouguetDir = "/usr/share/doc/opencv-doc/examples/data";

RigConfig bouguet_rig() {
  RigConfig rig;
  rig.name = "bouguet-stereo";
  rig.master = "left";
  for (const char* name : {"left", "right"}) {
    CameraConfig c;
    c.name = name;
    c.device = name;
    c.backend = Backend::kFake;
    c.side = Side::kFront;
    c.width = 640;
    c.height = 480;
    rig.cameras.push_back(c);
  }
  rig.board.cols = 9;
  rig.board.rows = 6;
  rig.board.square_mm = 30;
  rig.board.glass.thickness_mm = 0;
  rig.board.glass.estimate_index = false;
  rig.quality.max_rms_px = 1.0;
  rig.calibration.fix_aspect_ratio = true;  // as OpenCV's sample, whose published result we compare with
  return rig;
}

SetRecord frame_set(SetKind kind, const std::vector<std::string>& cameras) {
  SetRecord set;
  set.kind = kind;
  if (kind == SetKind::kIntrinsic) set.camera = cameras.front();
  for (const std::string& c : cameras) {
    FrameRecord f;
    f.camera = c;
    f.serial = c;
    set.frames.push_back(f);
  }
  return set;
}

// Bouguet's stereo pairs (Debian opencv-doc) as a two-camera opaque-board session: every pair a
// global set, every image (or the first `intrinsic_sets` of each camera) also an intrinsic set of
// its camera.
bool write_bouguet_session(const fs::path& dir, std::size_t intrinsic_sets = 14, int late_left = 0) {
  std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
  for (int k = 1; k <= 14; ++k) {
    char l[64], r[64];
    std::snprintf(l, sizeof l, "%s/left%02d.jpg", kBouguetDir, k);
    std::snprintf(r, sizeof r, "%s/right%02d.jpg", kBouguetDir, k);
    if (!fs::exists(l) || !fs::exists(r)) continue;
    pairs.emplace_back(cv::imread(l, cv::IMREAD_GRAYSCALE), cv::imread(r, cv::IMREAD_GRAYSCALE));
  }
  if (pairs.size() < 10) return false;
  SessionInfo info;
  info.rig = bouguet_rig();
  info.created = now_iso8601();
  info.rigcal_version = rigcal_version();
  info.host = "test";
  SessionWriter writer(dir.string(), info);
  // late_left k > 0: the left frame of pair k is that of pair k + 1 (a late trigger).
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const bool late = late_left > 0 && static_cast<std::size_t>(late_left) == k + 1 && k + 1 < pairs.size();
    writer.commit_set(frame_set(SetKind::kGlobal, {"left", "right"}),
                      {late ? pairs[k + 1].first : pairs[k].first, pairs[k].second});
  }
  for (std::size_t k = 0; k < pairs.size() && k < intrinsic_sets; ++k) {
    writer.commit_set(frame_set(SetKind::kIntrinsic, {"left"}), {pairs[k].first});
    writer.commit_set(frame_set(SetKind::kIntrinsic, {"right"}), {pairs[k].second});
  }
  return true;
}

// Runs the pipeline expecting bad input: a PipelineError whose message contains every one of `says`.
void expect_pipeline_error(const PipelineOptions& options, const std::vector<std::string>& says) {
  try {
    run_calibration_pipeline(options);
    ADD_FAILURE() << "expected a PipelineError";
  } catch (const PipelineError& e) {
    for (const std::string& s : says) EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << e.what();
  }
}

// A run on the Bouguet session with an intrinsics file that does not fit it.
PipelineOptions with_intrinsics(const fs::path& session, const fs::path& dir,
                                const CalibrationResult& intrinsics, const std::string& name) {
  save_calibration((dir / (name + ".yaml")).string(), intrinsics);
  PipelineOptions options;
  options.session_dir = session.string();
  options.intrinsics_path = (dir / (name + ".yaml")).string();
  options.out_dir = (dir / ("out-" + name)).string();
  return options;
}

const CameraCalibration& camera(const CalibrationResult& r, const std::string& name) {
  const CameraCalibration* c = find_camera(r, name);
  if (!c) throw std::runtime_error("no camera " + name);
  return *c;
}

class BouguetSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir("pipeline");
    available_ = write_bouguet_session(dir_->path() / "session");
  }
  static void TearDownTestSuite() { delete dir_; }
  void SetUp() override {
    if (!available_)
      GTEST_SKIP() << "Bouguet's images (Debian opencv-doc) are not installed in " << kBouguetDir;
  }
  static fs::path session() { return dir_->path() / "session"; }
  static inline test::ScratchDir* dir_ = nullptr;
  static inline bool available_ = false;
};

// OpenCV's published result for these images: f ~ 535.9 px, c ~ (342.3, 235.6), RMS ~0.4 px, baseline
// ~100 mm (Bouguet: T ~ [-99.8, 1.1, 0.05] mm at 30 mm squares). That f comes from the classic
// detector with cornerSubPix, which on left02, left09 and left13 lands 1.5-6 px away from the
// corner its grid neighbours and findChessboardCornersSB agree on; with rigcal's corners the RMS
// drops from 0.41 to 0.17 px and f (with cv::calibrateCamera as with rigcal) settles ~2.8 px lower,
// hence 3 px rather than the 2 px one would take on clean corners.
// rigcal-run --sets: ids and inclusive ranges; anything else is bad input naming the item.
TEST(CalibrationPipeline, SetSelectionReadsIdsAndRangesAndNamesWhatItCannot) {
  EXPECT_TRUE(parse_set_selection("").empty());
  EXPECT_EQ(parse_set_selection("11-20,25"), (std::vector<std::pair<int, int>>{{11, 20}, {25, 25}}));
  for (const std::string bad : {"abc", "3-", "5-3", "1,,2", "-4", "2x"}) {
    try {
      parse_set_selection(bad);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const PipelineError& e) {
      EXPECT_NE(std::string(e.what()).find("--sets " + bad), std::string::npos) << e.what();
    }
  }
}

TEST_F(BouguetSession, CalibratesToTheOpenCvReference) {
  PipelineOptions options;
  options.session_dir = session().string();
  options.out_dir = (dir_->path() / "out").string();
  const PipelineResult r = run_calibration_pipeline(options);
  const CameraCalibration& left = camera(r.calibration, "left");
  const CameraCalibration& right = camera(r.calibration, "right");
  EXPECT_NEAR(left.K(0, 0), 535.9, 3.0);
  EXPECT_NEAR(left.K(1, 1), 535.9, 3.0);
  EXPECT_NEAR(left.K(0, 2), 342.3, 2.0);
  EXPECT_NEAR(left.K(1, 2), 235.6, 2.0);
  EXPECT_LT(left.intrinsic_rms_px, 0.3);
  EXPECT_NEAR(right.t_mm.norm(), 100.0, 1.5);
  EXPECT_LT(right.t_mm(0), -95.0);  // the right camera sits along -x of the left one's frame
  EXPECT_LT(r.calibration.residuals.rms_px, 0.5);
  EXPECT_TRUE(r.quality_ok) << r.quality_reason;
  // Real images: no false alarm.
  EXPECT_TRUE(r.calibration.rejected_views.empty()) << r.calibration.rejected_views[0].reason;
  EXPECT_TRUE(r.calibration.camera_moves.empty());
  EXPECT_FALSE(r.calibration.refractive_index.estimated);
  // What was written reads back as what was returned.
  const CalibrationResult back = load_calibration(r.calibration_path);
  EXPECT_EQ(back.cameras.size(), 2u);
  EXPECT_DOUBLE_EQ(camera(back, "right").t_mm(0), right.t_mm(0));
  EXPECT_TRUE(fs::exists(r.report_path));
  EXPECT_TRUE(fs::exists(fs::path(options.out_dir) / "exports" / "opencv" / "stereo_left_right.yaml"));
  EXPECT_EQ(back.inputs.session_yaml_sha256, sha256_hex(read_file((session() / "session.yaml").string())));
  // The measurement keys: the covariance (joint: with the intrinsics) and the 3D acceptance test.
  ASSERT_TRUE(back.covariance.has_value());
  EXPECT_TRUE(back.covariance->includes_intrinsics);
  ASSERT_TRUE(back.validation_3d.has_value());
  ASSERT_EQ(back.validation_3d->pairs.size(), 1u);
  EXPECT_EQ(back.validation_3d->pairs[0].a, "left");
  EXPECT_EQ(back.validation_3d->pairs[0].b, "right");
  // The report's data, what its plots show on hover, holds the residuals calibration.yaml sums up:
  // every camera's and every set's RMS over the corners the outlier test kept, and the worst view
  // first, linked to its image in the session.
  const nlohmann::json data = test::report_page_data(read_file(r.report_path));
  ASSERT_EQ(data["cameras"].size(), back.cameras.size());
  std::map<int, std::pair<double, int>> set_sum2;
  for (std::size_t k = 0; k < back.cameras.size(); ++k) {
    EXPECT_EQ(data["cameras"][k]["name"], back.cameras[k].name);
    const nlohmann::json& o = data["observations"][k];
    const std::vector<int> outliers = o["outliers"];
    double sum2 = 0;
    int kept = 0;
    for (std::size_t i = 0; i < o["du"].size(); ++i) {
      if (std::find(outliers.begin(), outliers.end(), static_cast<int>(i)) != outliers.end()) continue;
      const double r2 = std::pow(o["du"][i].get<double>(), 2) + std::pow(o["dv"][i].get<double>(), 2);
      sum2 += r2;
      ++kept;
      set_sum2[o["set"][i]].first += r2;
      ++set_sum2[o["set"][i]].second;
    }
    EXPECT_EQ(kept, back.cameras[k].residuals.count) << back.cameras[k].name;
    EXPECT_EQ(outliers.size(), static_cast<std::size_t>(back.cameras[k].residuals.outliers));
    EXPECT_NEAR(std::sqrt(sum2 / kept), back.cameras[k].residuals.rms_px, 1e-4) << back.cameras[k].name;
  }
  for (const SetResult& set : back.sets) {
    const auto& [sum2, kept] = set_sum2[set.id];
    EXPECT_NEAR(std::sqrt(sum2 / kept), set.rms_px, 1e-4) << "set " << set.id;
  }
  const nlohmann::json& worst = data["views"][0];
  for (const nlohmann::json& view : data["views"])
    EXPECT_LE(view["rms"].get<double>(), worst["rms"].get<double>());
  const fs::path image =
      (fs::path(r.report_path).parent_path() / worst["image"].get<std::string>()).lexically_normal();
  EXPECT_EQ(image, (session() / "sets" / set_dir_name(worst["set"]) /
                    (back.cameras[worst["camera"].get<int>()].name + ".png"))
                       .lexically_normal());
  EXPECT_TRUE(fs::exists(image));
}

// Real images measured: the board's corners triangulated by the stereo pair in every view, lengths
// against the nominal 30 mm squares. The figures are printed per view for docs/measurement.md.
TEST_F(BouguetSession, TheBoardMeasuresAsTheCovariancePredicts) {
  PipelineOptions options;
  options.session_dir = session().string();
  options.out_dir = (dir_->path() / "measured").string();
  options.write_exports = false;
  options.validate_folds = 4;
  const PipelineResult r = run_calibration_pipeline(options);
  ASSERT_TRUE(r.calibration.validation_3d.has_value());
  const Validation3dFigures& all = r.calibration.validation_3d->all;
  // Held out: every set once, measured with the rig fitted without its fold; a little worse than
  // in-sample, as the prediction for new views says.
  ASSERT_TRUE(r.calibration.validation_3d->held_out.has_value());
  const Validation3dFigures& held = *r.calibration.validation_3d->held_out;
  EXPECT_EQ(held.sets, all.sets);
  EXPECT_EQ(held.lengths, all.lengths);
  EXPECT_GT(held.length_error_mm.rms, 0.9 * all.length_error_mm.rms);
  EXPECT_LT(held.length_error_mm.rms, 2.0 * held.length_error_mm.predicted_rms);
  EXPECT_TRUE(fs::exists(fs::path(options.out_dir) / "report" / "length_error.png"));
  EXPECT_TRUE(fs::exists(fs::path(options.out_dir) / "report" / "left_right_sigma3d.png"));
  EXPECT_TRUE(fs::exists(fs::path(options.out_dir) / "report" / "right_projection_sigma.png"));
  EXPECT_EQ(all.sets, static_cast<int>(r.calibration.sets.size()));
  // 9 x 6 corners: 6 C(9,2) + 9 C(6,2) + 2 sum_k (9-k)(6-k) = 216 + 135 + 200 pairs per full view,
  // fewer where a corner outlier was left out.
  EXPECT_LE(all.lengths, 551 * all.sets);
  EXPECT_GT(all.lengths, 500 * all.sets);
  EXPECT_GT(all.length_error_mm.rms, 0.0);
  EXPECT_LT(all.length_error_mm.rms, 1.5 * all.length_error_mm.predicted_rms);
  EXPECT_LT(all.shape_error_mm.rms, 1.5 * all.shape_error_mm.predicted_rms);
  // Per view, from the corners the solve kept.
  const MeasurementRig rig = measurement_rig(r.calibration, "bouguet");
  std::map<int, BoardSet> views;
  for (const SetResult& s : r.calibration.sets)
    views[s.id] = BoardSet{s.id, Pose{s.board_R, s.board_t_mm}, {}};
  for (const ResidualSample& x : r.residuals) {
    if (x.outlier) continue;
    BoardSet& b = views[x.set_id];
    if (b.views.size() < 2) b.views.resize(2, CameraCorners{});
    b.views[x.camera].camera = x.camera;
    b.views[x.camera].ids.push_back(x.corner);
    b.views[x.camera].pixels.push_back(x.pixel);
  }
  std::printf("view  length RMS mm  predicted  max mm   shape RMS mm  predicted\n");
  for (const auto& [id, b] : views) {
    const Validation3dFigures f = validate_3d(rig, BoardGrid{9, 6, 30}, {b}).figures.all;
    std::printf("%4d  %12.4f  %9.4f  %6.4f  %12.4f  %9.4f\n", id, f.length_error_mm.rms,
                f.length_error_mm.predicted_rms, f.length_error_mm.max, f.shape_error_mm.rms,
                f.shape_error_mm.predicted_rms);
    // Each view within what the covariance allows one view of 54 corners (one draw of its noise).
    EXPECT_LT(f.length_error_mm.rms, 2.5 * f.length_error_mm.predicted_rms) << "view " << id;
  }
  std::printf("all   %12.4f  %9.4f  %6.4f  %12.4f  %9.4f\n", all.length_error_mm.rms,
              all.length_error_mm.predicted_rms, all.length_error_mm.max, all.shape_error_mm.rms,
              all.shape_error_mm.predicted_rms);
  std::printf("held  %12.4f  %9.4f  %6.4f  %12.4f  %9.4f\n", held.length_error_mm.rms,
              held.length_error_mm.predicted_rms, held.length_error_mm.max, held.shape_error_mm.rms,
              held.shape_error_mm.predicted_rms);
}

// Real images, one frame from the wrong moment: the left image of pair 5 is that of pair 6. The
// view is named, with the cause, in the result, calibration.yaml and the report, and the rest
// calibrates as the clean session does.
TEST_F(BouguetSession, AFrameOfTheNextPairIsNamedAndTakenOut) {
  const fs::path late = dir_->path() / "late-session";
  ASSERT_TRUE(write_bouguet_session(late, 14, 5));
  PipelineOptions options;
  options.session_dir = late.string();
  options.out_dir = (dir_->path() / "out-late").string();
  options.write_exports = false;
  const PipelineResult r = run_calibration_pipeline(options);
  ASSERT_EQ(r.calibration.rejected_views.size(), 1u);
  const RejectedViewRecord& v = r.calibration.rejected_views[0];
  EXPECT_EQ(v.set, 5);
  EXPECT_FALSE(v.intrinsic);
  EXPECT_NE(v.reason.find("another trigger"), std::string::npos) << v.reason;
  EXPECT_NE(v.reason.find("only one other camera saw the set"), std::string::npos) << v.reason;
  EXPECT_TRUE(r.quality_ok) << r.quality_reason;
  EXPECT_LT(r.calibration.residuals.rms_px, 0.5);
  EXPECT_NEAR(camera(r.calibration, "right").t_mm.norm(), 100.0, 1.5);
  const CalibrationResult back = load_calibration(r.calibration_path);
  ASSERT_EQ(back.rejected_views.size(), 1u);
  EXPECT_EQ(back.rejected_views[0].reason, v.reason);
  EXPECT_NE(read_file(r.report_path).find("Views taken out"), std::string::npos);
}

// Intrinsics calibrated from the sets bring their uncertainty into the poses' 1 sigma; the same
// intrinsics given back with --intrinsics are taken as exact, so the 1 sigma shrinks, and the file
// says which it was.
TEST_F(BouguetSession, IntrinsicsFromAFileAreRecordedAndTakenAsExact) {
  PipelineOptions from_sets;
  from_sets.session_dir = session().string();
  from_sets.out_dir = (dir_->path() / "out-sets").string();
  from_sets.write_report = false;
  from_sets.write_exports = false;
  const PipelineResult a = run_calibration_pipeline(from_sets);
  EXPECT_EQ(load_calibration(a.calibration_path).inputs.intrinsics_file, "");

  PipelineOptions from_file = from_sets;
  from_file.out_dir = (dir_->path() / "out-file").string();
  from_file.intrinsics_path = a.calibration_path;
  from_file.write_report = true;
  const PipelineResult b = run_calibration_pipeline(from_file);
  EXPECT_NE(read_file(b.report_path).find("are taken as exact"), std::string::npos);
  EXPECT_EQ(load_calibration(b.calibration_path).inputs.intrinsics_file,
            fs::absolute(a.calibration_path).lexically_normal().string());
  const CameraCalibration &ra = camera(a.calibration, "right"), &rb = camera(b.calibration, "right");
  EXPECT_NEAR((ra.t_mm - rb.t_mm).norm(), 0.0, 1e-6);  // the same intrinsics, the same solution
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(rb.sigma.t_mm(i), ra.sigma.t_mm(i)) << i;
    EXPECT_LT(rb.sigma.rotation_deg(i), ra.sigma.rotation_deg(i)) << i;
  }
}

TEST_F(BouguetSession, NeverOverwritesAnEarlierResultWithoutForce) {
  PipelineOptions options;
  options.session_dir = session().string();
  options.out_dir = (dir_->path() / "out-force").string();
  options.write_report = false;
  options.write_exports = false;
  run_calibration_pipeline(options);
  const std::string before = read_file(options.out_dir + "/calibration.yaml");
  expect_pipeline_error(options, {"--force"});
  EXPECT_EQ(read_file(options.out_dir + "/calibration.yaml"), before);
  options.force = true;
  EXPECT_NO_THROW(run_calibration_pipeline(options));
}

TEST_F(BouguetSession, WrongBoardSizeInTheRigFileIsNamed) {
  RigConfig rig = bouguet_rig();
  rig.board.cols = 7;
  rig.board.rows = 4;
  const fs::path rig_path = dir_->path() / "wrong-board.yaml";
  save_rig_config(rig_path.string(), rig);
  PipelineOptions options;
  options.session_dir = session().string();
  options.rig_path = rig_path.string();
  options.out_dir = (dir_->path() / "out-wrong-board").string();
  // Named after the first set's two images, not the session's 42.
  int detected = 0;
  options.progress = [&](const PipelineProgress& p) { detected += p.stage == "detect" && p.done > 0; };
  expect_pipeline_error(options, {"the images show a 9x6 board", "board.inner_corners says 7x4"});
  EXPECT_LE(detected, 2);
  EXPECT_FALSE(fs::exists(fs::path(options.out_dir) / "calibration.yaml"));
}

TEST_F(BouguetSession, IntrinsicsFileForOtherCamerasIsRefused) {
  CalibrationResult other;
  other.master = "cam_a";
  CameraCalibration c;
  c.name = "cam_a";
  c.width = 640;
  c.height = 480;
  other.cameras.push_back(c);
  expect_pipeline_error(with_intrinsics(session(), dir_->path(), other, "other"),
                        {"no intrinsics for camera left"});
}

TEST_F(BouguetSession, IntrinsicsFileWithOtherImageSizeIsRefused) {
  CalibrationResult other;
  other.master = "left";
  for (const char* name : {"left", "right"}) {
    CameraCalibration c;
    c.name = name;
    c.width = 1280;
    c.height = 960;
    other.cameras.push_back(c);
  }
  expect_pipeline_error(with_intrinsics(session(), dir_->path(), other, "big"), {"1280x960"});
}

// Two-stage, each camera needs the rig file's quality.min_intrinsic_sets intrinsic sets: more than
// the session has is refused, naming the camera and the key.
TEST_F(BouguetSession, TwoStageRefusesFewerIntrinsicSetsThanTheRigAsks) {
  RigConfig rig = bouguet_rig();
  rig.quality.min_intrinsic_sets = 15;  // the session has 13 a camera
  const fs::path rig_path = dir_->path() / "fifteen-sets.yaml";
  save_rig_config(rig_path.string(), rig);
  PipelineOptions options;
  options.session_dir = session().string();
  options.rig_path = rig_path.string();
  options.two_stage = true;
  options.out_dir = (dir_->path() / "out-fifteen").string();
  expect_pipeline_error(options,
                        {"camera left", "13 intrinsic sets", "at least 15", "quality.min_intrinsic_sets"});
  EXPECT_FALSE(fs::exists(fs::path(options.out_dir) / "calibration.yaml"));
}

// A session with three intrinsic sets a camera: refused when the rig file asks for 4, calibrated
// when it asks for 3 (the default) or fewer.
TEST(CalibrationPipeline, TwoStageAcceptsAsFewIntrinsicSetsAsTheRigAsks) {
  test::ScratchDir dir("pipeline");
  if (!write_bouguet_session(dir.path() / "s", 3)) GTEST_SKIP() << "opencv-doc images not installed";
  PipelineOptions options;
  options.session_dir = (dir.path() / "s").string();
  options.two_stage = true;
  options.write_report = false;
  options.write_exports = false;
  RigConfig rig = bouguet_rig();
  for (const int asked : {4, 3, 2}) {
    rig.quality.min_intrinsic_sets = asked;
    const std::string name = "asks-" + std::to_string(asked);
    save_rig_config((dir.path() / (name + ".yaml")).string(), rig);
    options.rig_path = (dir.path() / (name + ".yaml")).string();
    options.out_dir = (dir.path() / name).string();
    if (asked > 3) {
      expect_pipeline_error(options,
                            {"camera left", "3 intrinsic sets", "at least 4", "quality.min_intrinsic_sets"});
      continue;
    }
    const PipelineResult r = run_calibration_pipeline(options);
    EXPECT_NEAR(camera(r.calibration, "left").K(0, 0), 535.9, 30.0) << asked;
    EXPECT_NEAR(camera(r.calibration, "right").t_mm.norm(), 100.0, 5.0) << asked;
  }
}

TEST(CalibrationPipeline, MissingSessionIsBadInput) {
  PipelineOptions options;
  options.session_dir = "/nonexistent/rigcal/session";
  EXPECT_THROW(run_calibration_pipeline(options), PipelineError);
}

TEST(CalibrationPipeline, EmptySessionIsBadInput) {
  test::ScratchDir dir("pipeline");
  SessionInfo info;
  info.rig = bouguet_rig();
  info.created = now_iso8601();
  info.rigcal_version = rigcal_version();
  SessionWriter writer((dir.path() / "s").string(), info);
  PipelineOptions options;
  options.session_dir = (dir.path() / "s").string();
  expect_pipeline_error(options, {"no sets"});
}

TEST(CalibrationPipeline, SetNamingAMissingImageIsWarnedAndSkipped) {
  test::ScratchDir dir("pipeline");
  if (!write_bouguet_session(dir.path() / "s")) GTEST_SKIP() << "opencv-doc images not installed";
  // Remove one image of a global set: the set is still used for the other camera.
  const fs::path victim =
      dir.path() / "s" / "sets" / set_dir_name(list_set_ids((dir.path() / "s").string())[0]) / "right.png";
  ASSERT_TRUE(fs::remove(victim));
  PipelineOptions options;
  options.session_dir = (dir.path() / "s").string();
  options.write_report = false;
  options.write_exports = false;
  const PipelineResult r = run_calibration_pipeline(options);
  bool warned = false;
  for (const std::string& w : r.warnings) warned |= w.find("right.png") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_NEAR(camera(r.calibration, "right").t_mm.norm(), 100.0, 1.5);
}

TEST(CalibrationPipeline, CorruptImageIsSkippedWithAWarning) {
  test::ScratchDir dir("pipeline");
  if (!write_bouguet_session(dir.path() / "s")) GTEST_SKIP() << "opencv-doc images not installed";
  const std::vector<int> ids = list_set_ids((dir.path() / "s").string());
  const fs::path victim = dir.path() / "s" / "sets" / set_dir_name(ids[1]) / "left.png";
  const std::string bytes = read_file(victim.string());
  std::ofstream(victim, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 3);
  PipelineOptions options;
  options.session_dir = (dir.path() / "s").string();
  options.write_report = false;
  options.write_exports = false;
  const PipelineResult r = run_calibration_pipeline(options);
  bool warned = false;
  for (const std::string& w : r.warnings) warned |= w.find(victim.string()) != std::string::npos;
  EXPECT_TRUE(warned);
}

}  // namespace
}  // namespace rigcal
