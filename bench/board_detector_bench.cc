// Board detection on 2592x2048 frames (the acA2500's size) on one core: rigcal's detect_board
// beside plain findChessboardCornersSB at full resolution, in the same run, on views with and
// without a board. Prints Google Benchmark's table, then the median and worst time per image of
// each method over all the views (the figures quoted in docs/detection.md). Then the hard corpus
// (detection_corpus.h), one row per class: found by ours / SB (EXHAUSTIVE | ACCURACY, full
// resolution) / the classic detector (full resolution, CALIB_CB_NORMALIZE_IMAGE | CALIB_CB_FAST_CHECK), the
// mean corner error of ours and SB against the truth, our median and worst time, SB's, and the ratios.
// Then the real frames Debian ships (Bouguet's opencv-doc images, MRPT's stereo-calib pairs): the
// same two detectors on each image in the same run, with the ratio per image.
//
//   board_detector_bench [--sb=0] [--corpus=0]   (--sb=0 skips the seconds-per-image SB runs,
//                                                 --corpus=0 the hard corpus)

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/sim/detection_corpus.h"
#include "support/checkerboard_render.h"
#include "support/corpus_case_image.h"
#include "support/thread_cpu_time.h"

namespace {

struct Frame {
  std::string name;
  cv::Mat image;
  bool has_board;
};

rigcal::test::ViewSpec spec(double turn, double tx, double ty, double blur, double distance) {
  rigcal::test::ViewSpec v;
  v.cols = 14;
  v.rows = 13;
  v.square = 20;
  v.size = cv::Size(2592, 2048);
  v.focal_px = 2600;
  v.distance = distance;
  v.turn_deg = turn;
  v.tilt_x_deg = tx;
  v.tilt_y_deg = ty;
  v.blur_sigma_px = blur;
  v.noise_sigma = 2;
  v.supersample = 4;
  return v;
}

cv::Mat clutter(std::uint64_t seed) {
  // An indoor-looking frame without a board: gradient, blobs, rectangles and straight edges.
  cv::Mat img(2048, 2592, CV_8U);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<uchar>(y, x) = static_cast<uchar>(60 + 80 * x / img.cols + 40 * y / img.rows);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> X(0, 2591), Y(0, 2047), S(20, 400), V(0, 255);
  for (int k = 0; k < 120; ++k) {
    const cv::Point p(X(rng), Y(rng));
    if (k % 2)
      cv::rectangle(img, p, p + cv::Point(S(rng), S(rng)), cv::Scalar(V(rng)), cv::FILLED);
    else
      cv::circle(img, p, S(rng) / 2, cv::Scalar(V(rng)), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(), 1.2);
  cv::Mat noise(img.size(), CV_8S);
  cv::randn(noise, 0, 3);
  cv::add(img, noise, img, cv::noArray(), CV_8U);
  return img;
}

const std::vector<Frame>& frames() {
  static const std::vector<Frame> f = [] {
    std::vector<Frame> out;
    auto add = [&](const char* name, const rigcal::test::ViewSpec& v) {
      out.push_back({name, rigcal::test::to_mono8(rigcal::test::render_view(v).image), true});
    };
    add("board_frontal", spec(0, 0, 0, 0.8, 650));
    add("board_tilted45_turned", spec(35, 45, 10, 0.8, 700));
    add("board_tilted60", spec(90, 0, 60, 0.8, 650));
    add("board_far", spec(10, 15, 10, 0.8, 1400));
    add("board_blurred", spec(0, 20, 0, 3.0, 700));
    rigcal::test::ViewSpec partial = spec(0, 10, 0, 0.8, 500);
    partial.offset_px = cv::Point2d(900, 0);
    add("board_partial", partial);
    out.push_back({"no_board_clutter", clutter(1), false});
    out.push_back({"no_board_clutter2", clutter(2), false});
    out.push_back({"all_black", cv::Mat::zeros(2048, 2592, CV_8U), false});
    return out;
  }();
  return f;
}

std::map<std::string, std::vector<double>> g_times;  // method -> per-image times (ms)

using rigcal::test::thread_cpu_ms;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void BM_detect_board(benchmark::State& state) {
  const Frame& f = frames()[static_cast<size_t>(state.range(0))];
  rigcal::DetectorOptions o;
  o.cols = 14;
  o.rows = 13;
  std::vector<double> wall, cpu;
  bool found = false;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    const rigcal::BoardDetection d = rigcal::detect_board(f.image, o);
    cpu.push_back(thread_cpu_ms() - c0);
    wall.push_back(ms_since(t0));
    found = !d.corners.empty();
    benchmark::DoNotOptimize(d);
  }
  std::sort(wall.begin(), wall.end());
  std::sort(cpu.begin(), cpu.end());
  g_times["detect_board (wall)"].push_back(wall[wall.size() / 2]);
  g_times["detect_board (cpu)"].push_back(cpu[cpu.size() / 2]);
  state.SetLabel(f.name + (found ? " located" : " not located"));
}

void BM_findChessboardCornersSB_full(benchmark::State& state) {
  const Frame& f = frames()[static_cast<size_t>(state.range(0))];
  std::vector<cv::Point2f> corners;
  bool found = false;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    found = cv::findChessboardCornersSB(f.image, cv::Size(14, 13), corners, 0);
    g_times["findChessboardCornersSB (cpu)"].push_back(thread_cpu_ms() - c0);
    g_times["findChessboardCornersSB (wall)"].push_back(ms_since(t0));
  }
  state.SetLabel(f.name + (found ? " found" : " not found"));
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double worst(const std::vector<double>& v) { return v.empty() ? 0 : *std::max_element(v.begin(), v.end()); }

// "0.015x"; empty where there is nothing to divide by (SB not run).
std::string ratio(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3fx", value);
  return text;
}
std::string ratio(double ours, double sb) { return sb > 0 ? ratio(ours / sb) : ""; }

void run_hard_corpus(bool with_sb) {
  struct Row {
    int views = 0, ours = 0, sb = 0, classic = 0;
    std::vector<double> ours_ms, sb_ms, ours_err, sb_err;
  };
  std::map<std::string, Row> rows;
  std::vector<std::string> order;
  std::vector<double> all_ms, all_sb_ms;
  for (const rigcal::CorpusCase& c : rigcal::render_detection_corpus(rigcal::CorpusOptions{})) {
    const rigcal::LoadedImage img = rigcal::test::decode_case(c);
    const cv::Mat gray = rigcal::to_gray8(img.image, "");
    rigcal::DetectorOptions o;
    o.cols = c.cols;
    o.rows = c.rows;
    o.side = c.side;
    o.need_unique_orientation = rigcal::board_orientation_problem(c.cols, c.rows).empty();
    if (!rows.count(c.cls)) order.push_back(c.cls);
    Row& r = rows[c.cls];
    ++r.views;
    double c0 = thread_cpu_ms();
    const rigcal::BoardDetection d = rigcal::detect_board(img.image, o);
    r.ours_ms.push_back(thread_cpu_ms() - c0);
    all_ms.push_back(r.ours_ms.back());
    if (d.found) {
      ++r.ours;
      r.ours_err.push_back(rigcal::test::mean_nearest_error(d.corners, c.truth));
    }
    std::vector<cv::Point2f> pts;
    // Without the adaptive threshold of OpenCV's default flags, with its fast check, as a live view
    // would call it: with the default flags some of these views cost it minutes at full size.
    r.classic += cv::findChessboardCorners(gray, cv::Size(c.cols, c.rows), pts,
                                           cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (with_sb) {
      c0 = thread_cpu_ms();
      const bool found = cv::findChessboardCornersSB(gray, cv::Size(c.cols, c.rows), pts,
                                                     cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
      r.sb_ms.push_back(thread_cpu_ms() - c0);
      all_sb_ms.push_back(r.sb_ms.back());
      if (found) {
        ++r.sb;
        r.sb_err.push_back(rigcal::test::mean_nearest_error(pts, c.truth));
      }
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  std::printf("\nhard corpus, per image on one core (thread CPU)\n");
  std::printf(
      "| class | found ours / SB / classic | mean error ours | mean error SB | ours median ms | ours worst "
      "ms | SB median ms | SB worst ms | ratio of medians | ratio of worsts |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& cls : order) {
    const Row& r = rows[cls];
    std::printf("| %s | %d / %d / %d of %d | %.4f px | %.4f px | %.1f | %.1f | %.0f | %.0f | %s | %s |\n",
                cls.c_str(), r.ours, r.sb, r.classic, r.views, mean(r.ours_err), mean(r.sb_err),
                median(r.ours_ms), worst(r.ours_ms), median(r.sb_ms), worst(r.sb_ms),
                ratio(median(r.ours_ms), median(r.sb_ms)).c_str(),
                ratio(worst(r.ours_ms), worst(r.sb_ms)).c_str());
  }
  std::printf("hard corpus, detect_board over %zu images: median %.1f ms, worst %.1f ms", all_ms.size(),
              median(all_ms), worst(all_ms));
  if (with_sb)
    std::printf("; SB median %.0f ms, worst %.0f ms; ratio of medians %s, of worsts %s", median(all_sb_ms),
                worst(all_sb_ms), ratio(median(all_ms), median(all_sb_ms)).c_str(),
                ratio(worst(all_ms), worst(all_sb_ms)).c_str());
  std::printf("\n");
}

// Real frames: every image of each set that exists on this machine, ours and SB on the same image.
void run_real_frames(bool with_sb) {
  struct Set {
    const char* name;
    std::vector<std::string> paths;
  };
  std::vector<Set> sets(2);
  sets[0].name = "Bouguet (opencv-doc), 640x480, 9x6";
  for (const char* side : {"left", "right"})
    for (int k = 1; k <= 14; ++k) {
      char path[96];
      std::snprintf(path, sizeof path, "/usr/share/doc/opencv-doc/examples/data/%s%02d.jpg", side, k);
      sets[0].paths.push_back(path);
    }
  sets[1].name = "MRPT stereo-calib (mrpt-common), 1024x768, 9x6";
  for (int k = 0; k < 4; ++k)
    for (const char* side : {"left", "right"})
      sets[1].paths.push_back("/usr/share/mrpt/datasets/stereo-calib/" + std::to_string(k) + "_" + side +
                              ".jpg");
  std::printf("\nreal frames, per image on one core (thread CPU); ratio = ours / SB on the same image\n");
  std::printf(
      "| images | found ours / SB of n | ours median ms | ours worst ms | SB median ms | SB worst ms | ratio "
      "median | ratio worst |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const Set& set : sets) {
    std::vector<double> ours_ms, sb_ms, ratios;
    int n = 0, ours = 0, sb = 0;
    for (const std::string& path : set.paths) {
      const rigcal::LoadedImage img = rigcal::load_image(path);
      if (!img.error.empty()) continue;
      ++n;
      rigcal::DetectorOptions o;
      o.cols = 9;
      o.rows = 6;
      std::vector<double> repeats;
      bool found = false;
      for (int k = 0; k < 3; ++k) {
        const double c0 = thread_cpu_ms();
        found = rigcal::detect_board(img.image, o).found;
        repeats.push_back(thread_cpu_ms() - c0);
      }
      ours += found;
      ours_ms.push_back(median(repeats));
      if (!with_sb) continue;
      const cv::Mat gray = rigcal::to_gray8(img.image, "");
      std::vector<cv::Point2f> pts;
      const double c0 = thread_cpu_ms();
      sb += cv::findChessboardCornersSB(gray, cv::Size(9, 6), pts,
                                        cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
      sb_ms.push_back(thread_cpu_ms() - c0);
      ratios.push_back(ours_ms.back() / sb_ms.back());
    }
    if (n == 0) {
      std::printf("| %s | not installed | | | | | | |\n", set.name);
      continue;
    }
    std::printf("| %s | %d / %d of %d | %.1f | %.1f | %.0f | %.0f | %s | %s |\n", set.name, ours, sb, n,
                median(ours_ms), worst(ours_ms), median(sb_ms), worst(sb_ms),
                ratios.empty() ? "" : ratio(median(ratios)).c_str(),
                ratios.empty() ? "" : ratio(worst(ratios)).c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // one core: the per-image figures docs/detection.md quotes
  bool with_sb = true, with_corpus = true;
  std::vector<char*> args;
  for (int k = 0; k < argc; ++k) {
    if (std::strcmp(argv[k], "--sb=0") == 0)
      with_sb = false;
    else if (std::strcmp(argv[k], "--corpus=0") == 0)
      with_corpus = false;
    else
      args.push_back(argv[k]);
  }
  const int n = static_cast<int>(frames().size());
  for (int k = 0; k < n; ++k)
    benchmark::RegisterBenchmark(("detect_board/" + frames()[static_cast<size_t>(k)].name).c_str(),
                                 BM_detect_board)
        ->Arg(k)
        ->Iterations(7)
        ->Unit(benchmark::kMillisecond);
  if (with_sb)
    for (int k = 0; k < n; ++k)
      benchmark::RegisterBenchmark(
          ("findChessboardCornersSB_full/" + frames()[static_cast<size_t>(k)].name).c_str(),
          BM_findChessboardCornersSB_full)
          ->Arg(k)
          ->Iterations(1)
          ->Unit(benchmark::kMillisecond);
  int argn = static_cast<int>(args.size());
  benchmark::Initialize(&argn, args.data());
  benchmark::RunSpecifiedBenchmarks();
  for (auto& [method, t] : g_times) {
    std::sort(t.begin(), t.end());
    std::printf("%-32s per image over %zu frames of 2592x2048: median %.1f ms, worst %.1f ms\n",
                method.c_str(), t.size(), t[t.size() / 2], t.back());
  }
  if (with_corpus) run_hard_corpus(with_sb);
  run_real_frames(with_sb);
  benchmark::Shutdown();
  return 0;
}
