// rigcal-triangulate end to end: OBS.csv of a synthetic rig's exact pixels in, POINTS.csv with the
// true points and their sigma out; bad input named by file and line, exit 2, nothing written.

#include <gtest/gtest.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rigcal/calib/formats/calibration_file.h"
#include "rigcal/calib/measure/measurement_rig.h"
#include "rigcal/calib/measure/rig_point_projection.h"
#include "support/child_process.h"
#include "support/scratch_dir.h"
#include "support/solved_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;

// rigcal-triangulate with `args`, stdout and stderr together (what a user reads).
struct ToolRun {
  int code;
  std::string out;
};

ToolRun run(const std::vector<std::string>& args, const std::string& scratch) {
  std::vector<std::string> argv = {RIGCAL_TRIANGULATE_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  const test::RunResult r = test::run_program(argv, scratch);
  return {r.code, r.out + r.err};
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::vector<std::vector<std::string>> read_csv(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

class RigcalTriangulate : public ::testing::Test {
 protected:
  void SetUp() override {
    save_calibration(calibration_.string(), solved_.calibration);
    rig_ = measurement_rig(solved_.calibration, "solved");
    // Points in front of the board, seen by all four cameras (the back ones through no glass: the
    // tool measures in air unless told --through-board-of-set).
    const Pose board = solved_.rig.truth.master_from_board[0];
    for (double x : {20.0, 90.0, 150.0}) points_.push_back(board * Eigen::Vector3d(x, 70, -15));
  }

  std::string observations(const std::vector<int>& cameras) const {
    std::string csv = "point,camera,u,v\n";
    for (std::size_t i = 0; i < points_.size(); ++i) {
      for (int k : cameras) {
        const MeasurementCamera& c = rig_.cameras[static_cast<std::size_t>(k)];
        const auto pose = pose_to_params(solved_.rig.truth.camera_from_master[k]);
        Eigen::Vector2d px;
        EXPECT_TRUE(project_rig_point<double>(solved_.rig.truth.intrinsics[k].p.data(), pose.data(), c.side,
                                              nullptr, 1.0, 0.0, points_[i], &px));
        char row[160];
        std::snprintf(row, sizeof row, "p%zu,%s,%.17g,%.17g\n", i, c.name.c_str(), px.x(), px.y());
        csv += row;
      }
    }
    return csv;
  }

  const test::ScratchDir scratch_{"rigcal-triangulate"};
  const fs::path dir_ = scratch_.path();
  const fs::path calibration_ = dir_ / "calibration.yaml";
  const fs::path obs_ = dir_ / "obs.csv";
  const fs::path out_ = dir_ / "points.csv";
  ToolRun triangulate(const std::vector<std::string>& extra) const {
    std::vector<std::string> args = {"--calibration", calibration_.string(), "--observations", obs_.string(),
                                     "--out",         out_.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args, dir_.string());
  }

  const testing::SolvedRig solved_ = testing::solve_rig_jointly(testing::distorted_four_camera_rig(0.1, 4));
  MeasurementRig rig_;
  std::vector<Eigen::Vector3d> points_;
};

TEST_F(RigcalTriangulate, WritesThePointsWithTheirSigma) {
  write(obs_, observations({0, 1, 2, 3}));
  const ToolRun r = triangulate({"--covariance"});
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("3 points"), std::string::npos) << r.out;
  const auto rows = read_csv(out_);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"point", "x_mm", "y_mm", "z_mm", "sigma_x_mm", "sigma_y_mm",
                                               "sigma_z_mm", "rms_px", "cameras", "cov_xx_mm2", "cov_xy_mm2",
                                               "cov_xz_mm2", "cov_yy_mm2", "cov_yz_mm2", "cov_zz_mm2"}));
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const auto& row = rows[i + 1];
    ASSERT_EQ(row.size(), 15u);
    EXPECT_EQ(row[0], "p" + std::to_string(i));
    EXPECT_EQ(row[8], "4");
    for (int a = 0; a < 3; ++a) {
      const double sigma = std::stod(row[4 + a]);
      EXPECT_GT(sigma, 0);
      EXPECT_LT(sigma, 0.1);
      // The calibration's error is what separates the result from the truth: within 4 sigma.
      EXPECT_LT(std::abs(std::stod(row[1 + a]) - points_[i](a)), 4 * sigma) << "point " << i << " axis " << a;
      EXPECT_NEAR(std::stod(row[9 + (a == 0   ? 0
                                     : a == 1 ? 3
                                              : 5)]),
                  sigma * sigma, 1e-12 + 1e-9 * sigma * sigma);
    }
  }
  // Without the calibration's uncertainty, and with a given pixel sigma: smaller, by what it leaves out.
  const ToolRun r2 = triangulate({"--no-calibration-uncertainty", "--pixel-sigma", "0.1"});
  ASSERT_EQ(r2.code, 0) << r2.out;
  const auto pixel_only = read_csv(out_);
  ASSERT_EQ(pixel_only[0].size(), 9u);
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_LT(std::stod(pixel_only[i][6]), std::stod(rows[i][6]));
}

TEST_F(RigcalTriangulate, BadInputIsNamedAndNothingIsWritten) {
  const std::string good = observations({0, 1});
  struct Case {
    std::string csv;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"point,camera,u,v\np0,cam9,1,2\np0,front1,3,4\n",
       "obs.csv:2: camera 'cam9' is not in the calibration"},
      {"point,camera,u,v\np0,front1,1,2\np1,front1,3,4\np1,front2,300,400\n",
       "obs.csv:2: point p0: a point needs two cameras"},
      {"point,camera,u,v\np0,front1,1,x\np0,front2,3,4\n", "line \"2\""},
      {"point,camera,x,v\np0,front1,1,2\n", "Extra column \"x\" in header"},
      {"point,camera,u,v\n", "no observations"},
  };
  for (const Case& c : cases) {
    write(obs_, c.csv);
    fs::remove(out_);
    const ToolRun r = triangulate({});
    EXPECT_EQ(r.code, 2) << c.csv << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out_)) << c.csv;
  }
  // A calibration from before the covariance: measured, with the calibration term said absent.
  CalibrationResult old = solved_.calibration;
  old.covariance.reset();
  save_calibration(calibration_.string(), old);
  write(obs_, good);
  const ToolRun r = triangulate({});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("carries no covariance"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("calibration's uncertainty is absent"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace rigcal
