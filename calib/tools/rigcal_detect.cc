// rigcal-detect: finds the board's inner corners in images, numbered in the board frame
// (docs/detection.md), prints one line per image and optionally writes mrcal's corners.vnl.
// With --session it detects every frame of a session exactly as rigcal-run does
// (rig_detector_options), and the corners.vnl names the frames as rigcal-run --corners reads them.
// Exit codes: 0 every image was read (boards found or not), 2 bad arguments or an unreadable
// image, 1 other failures (writing the output).

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/detect/corner_cache.h"
#include "rigcal/calib/detect/corners_vnl.h"
#include "rigcal/calib/detect/rig_detector_options.h"
#include "rigcal/calib/detect/session_detections.h"
#include "rigcal/calib/formats/format_error.h"
#include "rigcal/version.h"

namespace {

// One image to detect: the name printed and written to corners.vnl, the file, how.
struct Job {
  std::string name;
  std::string path;
  rigcal::DetectorOptions options;
  std::string bayer;
};

struct Result {
  rigcal::BoardDetection det;
  bool readable = false;
  std::string error;  // an exception from the cache or the detector
};

// Where a job list comes from, and the board its corners.vnl describes.
struct Jobs {
  std::vector<Job> jobs;
  int cols = 0;
  int rows = 0;
};

// Every frame of the session with rigcal-run's options for it (rig_detector_options); false
// (after saying why) for a bad session or rig file.
bool session_jobs(const std::string& session, const std::string& rig_path, Jobs* out) {
  try {
    const rigcal::RigConfig rig =
        rig_path.empty() ? rigcal::load_session_info(session).rig : rigcal::load_rig_config(rig_path);
    std::vector<std::string> warnings;
    for (const rigcal::SessionFrame& f : rigcal::list_session_frames(session, rig, &warnings)) {
      out->jobs.push_back(
          {f.file, f.path, rigcal::rig_detector_options(rig, f.camera, f.kind), f.bayer_pattern});
    }
    for (const std::string& w : warnings) std::fprintf(stderr, "rigcal-detect: warning: %s\n", w.c_str());
    out->cols = rig.board.cols;
    out->rows = rig.board.rows;
    return true;
  } catch (const rigcal::FormatError& e) {
    std::fprintf(stderr, "rigcal-detect: %s\n", e.what());
    return false;
  }
}

// The image files with the options given on the command line; false (after saying why) for a
// missing or malformed --board.
bool image_jobs(const std::string& board, const std::vector<std::string>& images, const std::string& side,
                bool intrinsic, const std::string& bayer, rigcal::DetectorOptions opt, Jobs* out) {
  if (board.empty() || images.empty()) {
    std::fprintf(stderr, "rigcal-detect: give --board COLSxROWS and image files, or --session DIR\n");
    return false;
  }
  // COLSxROWS; parsed by hand (std::regex trips GCC 12's maybe-uninitialized under sanitizers).
  const size_t x = board.find_first_of("xX");
  const auto all_digits = [](const std::string& t) {
    return !t.empty() && t.size() <= 4 && t.find_first_not_of("0123456789") == std::string::npos;
  };
  if (x == std::string::npos || !all_digits(board.substr(0, x)) || !all_digits(board.substr(x + 1))) {
    std::fprintf(stderr, "rigcal-detect: --board must be COLSxROWS (e.g. 9x6), got '%s'\n", board.c_str());
    return false;
  }
  opt.cols = out->cols = std::stoi(board.substr(0, x));
  opt.rows = out->rows = std::stoi(board.substr(x + 1));
  opt.side = side == "back" ? rigcal::Side::kBack : rigcal::Side::kFront;
  opt.need_unique_orientation = !intrinsic;
  for (const std::string& image : images) out->jobs.push_back({image, image, opt, bayer});
  return true;
}

// Every job's detection, in parallel, through the corner cache when there is one.
std::vector<Result> detect_all(const std::vector<Job>& jobs, int threads, const std::string& cache_dir) {
  // One image per worker; OpenCV's own threads would only compete with them.
  cv::setNumThreads(1);
  std::optional<rigcal::CornerCache> cache;
  if (!cache_dir.empty()) cache.emplace(cache_dir);
  std::vector<Result> results(jobs.size());
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, jobs.size(), [&](size_t k) {
      try {
        results[k].det = rigcal::detect_board_in_file(jobs[k].path, jobs[k].options, jobs[k].bayer,
                                                      cache ? &*cache : nullptr, &results[k].readable);
      } catch (const std::exception& e) {
        results[k].error = e.what();
      }
    });
  });
  return results;
}

struct Tally {
  int found = 0, unreadable = 0, failed = 0;
};

// One line per image and the summary; the readable images' rows of corners.vnl into *vnl.
Tally print_results(const std::vector<Job>& jobs, const std::vector<Result>& results,
                    std::vector<rigcal::VnlEntry>* vnl) {
  Tally n;
  std::vector<double> times;
  for (size_t k = 0; k < jobs.size(); ++k) {
    const Result& r = results[k];
    const rigcal::BoardDetection& d = r.det;
    if (!r.error.empty()) {
      std::printf("%s: error: %s\n", jobs[k].name.c_str(), r.error.c_str());
      ++n.failed;
      continue;
    }
    times.push_back(d.elapsed_ms);
    if (!r.readable) {
      std::printf("%s: unreadable: %s\n", jobs[k].name.c_str(), d.reason.c_str());
      ++n.unreadable;
      continue;
    }
    rigcal::VnlEntry e;
    e.filename = jobs[k].name;
    if (d.found) {
      ++n.found;
      e.corners = d.corners;
      e.levels.assign(d.corners.size(), 0);
      std::printf("%s: found (%s, %s) %.1f ms  edge %.2f px  area %.1f%%  tilt %.1f deg%s\n",
                  jobs[k].name.c_str(), d.method.c_str(), d.luminance.c_str(), d.elapsed_ms, d.sharpness,
                  100 * d.area_fraction, d.tilt_deg,
                  d.orientation_unique ? "" : "  (ids consistent within the view only)");
    } else {
      std::printf("%s: not found: %s (%.1f ms)\n", jobs[k].name.c_str(), d.reason.c_str(), d.elapsed_ms);
    }
    vnl->push_back(std::move(e));
  }
  std::sort(times.begin(), times.end());
  const double median = times.empty() ? 0 : times[times.size() / 2];
  std::printf("%zu images: %d found, %zu without board, %d unreadable; median %.1f ms, worst %.1f ms\n",
              jobs.size(), n.found, jobs.size() - n.found - n.unreadable - n.failed, n.unreadable, median,
              times.empty() ? 0 : times.back());
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal-detect: checkerboard corners numbered in the board frame"};
  app.set_version_flag("--version", std::string("rigcal-detect ") + rigcal::kVersion);
  std::string board, side = "front", out, cache_dir, bayer, session, rig_path;
  int threads = 0;
  bool intrinsic = false;
  std::vector<std::string> images;
  rigcal::DetectorOptions opt;
  auto* board_opt = app.add_option("--board", board, "Inner corners COLSxROWS, e.g. 9x6 (images)");
  auto* session_opt =
      app.add_option("--session", session,
                     "Detect every frame of this session as rigcal-run does: board, sides and set kinds "
                     "from its rig; --out then names the frames relative to the session, for "
                     "rigcal-run --corners");
  app.add_option("--config", rig_path,
                 "With --session: the rig file to use instead of the one in session.yaml")
      ->needs(session_opt);
  auto* side_opt =
      app.add_option("--side", side, "front: sees the print directly; back: through the glass (mirrored)")
          ->capture_default_str()
          ->check(CLI::IsMember({"front", "back"}));
  app.add_option("--out", out, "Write mrcal's corners.vnl here");
  app.add_option("--threads", threads, "Worker threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--cache", cache_dir, "Corner cache directory (reruns skip detection)");
  auto* bayer_opt = app.add_option("--bayer", bayer, "Images are raw Bayer with this pattern")
                        ->check(CLI::IsMember({"RGGB", "BGGR", "GRBG", "GBRG"}));
  auto* intrinsic_opt = app.add_flag(
      "--intrinsic", intrinsic,
      "Intrinsic images: accept boards whose orientation is ambiguous (ids consistent per view)");
  // The gates differ from rigcal-run's only when asked for, and never with --session.
  auto* edge_opt =
      app.add_option("--max-edge-width", opt.max_edge_width_px, "Blur gate: largest edge width in px")
          ->capture_default_str();
  auto* area_opt =
      app.add_option("--min-area", opt.min_area_fraction, "Smallest board area as a fraction of the image")
          ->capture_default_str();
  auto* tilt_opt =
      app.add_option("--max-tilt", opt.max_tilt_deg, "Largest board tilt in degrees")->capture_default_str();
  auto* focal_opt =
      app.add_option("--focal", opt.focal_px, "Focal length in px for the tilt estimate (0: estimate)")
          ->capture_default_str();
  auto* images_opt = app.add_option("images", images, "Image files");
  for (CLI::Option* o :
       {board_opt, side_opt, bayer_opt, intrinsic_opt, edge_opt, area_opt, tilt_opt, focal_opt, images_opt}) {
    session_opt->excludes(o);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  Jobs jobs;
  const bool listed = session.empty() ? image_jobs(board, images, side, intrinsic, bayer, opt, &jobs)
                                      : session_jobs(session, rig_path, &jobs);
  if (!listed) return 2;
  for (const Job& job : jobs.jobs) {
    try {
      rigcal::validate_detector_options(job.options);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "rigcal-detect: %s%s\n", session.empty() ? "" : (job.name + ": ").c_str(),
                   e.what());
      return 2;
    }
  }

  const std::vector<Result> results = detect_all(jobs.jobs, threads, cache_dir);
  std::vector<rigcal::VnlEntry> vnl;
  const Tally n = print_results(jobs.jobs, results, &vnl);
  if (!out.empty()) {
    try {
      rigcal::write_corners_vnl(out, vnl, jobs.cols, jobs.rows);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "rigcal-detect: cannot write %s: %s\n", out.c_str(), e.what());
      return 1;
    }
  }
  if (n.failed > 0) return 1;
  return n.unreadable > 0 ? 2 : 0;
}
