#include "rigcal/calib/detect/session_detections.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "rigcal/calib/detect/corners_vnl.h"
#include "rigcal/calib/detect/rig_detector_options.h"
#include "rigcal/calib/formats/fixed_decimals.h"
#include "rigcal/calib/formats/format_error.h"

namespace rigcal {

namespace {

namespace fs = std::filesystem;

std::string normal_name(const fs::path& p) { return p.lexically_normal().generic_string(); }

// The mean grey of the inner squares the ids call black, and of those they call white, each
// sampled at the square's centre (the mean of its four corners) over a patch a quarter of its size.
void square_means(const cv::Mat& gray, const std::vector<cv::Point2f>& c, int cols, int rows, double* black,
                  double* white) {
  double sum[2] = {0, 0};
  int count[2] = {0, 0};
  for (int b = 0; b + 1 < rows; ++b) {
    for (int a = 0; a + 1 < cols; ++a) {
      const cv::Point2f& p00 = c[static_cast<size_t>(corner_id(a, b, cols))];
      const cv::Point2f& p10 = c[static_cast<size_t>(corner_id(a + 1, b, cols))];
      const cv::Point2f& p01 = c[static_cast<size_t>(corner_id(a, b + 1, cols))];
      const cv::Point2f& p11 = c[static_cast<size_t>(corner_id(a + 1, b + 1, cols))];
      const cv::Point2f centre = (p00 + p10 + p01 + p11) * 0.25f;
      const double side = std::min(cv::norm(p10 - p00), cv::norm(p01 - p00));
      const int patch = std::max(1, static_cast<int>(side / 4) | 1);
      cv::Mat sample;
      cv::getRectSubPix(gray, cv::Size(patch, patch), centre, sample, CV_32F);
      const int k = square_is_black(a, b) ? 0 : 1;
      sum[k] += cv::mean(sample)[0];
      ++count[k];
    }
  }
  *black = count[0] ? sum[0] / count[0] : 0;
  *white = count[1] ? sum[1] / count[1] : 0;
}

}  // namespace

std::vector<SessionFrame> list_session_frames(const std::string& session_dir, const RigConfig& rig,
                                              std::vector<std::string>* warnings) {
  std::vector<SessionFrame> frames;
  const std::vector<int> ids = list_set_ids(session_dir);
  if (ids.empty()) throw FormatError(session_dir, 0, "", "the session has no sets (sets/NNNNNN/set.yaml)");
  for (int id : ids) {
    const fs::path rel_dir = fs::path("sets") / set_dir_name(id);
    const std::string set_dir = (fs::path(session_dir) / rel_dir).string();
    const SetRecord set = load_set_record(set_dir);
    for (const FrameRecord& frame : set.frames) {
      const int camera = rig.camera_index(frame.camera);
      if (camera < 0) {
        throw FormatError(set_dir + "/set.yaml", 0, "camera",
                          "frame of camera '" + frame.camera + "', which the rig file does not have");
      }
      const fs::path path = fs::path(set_dir) / frame.file;
      if (!fs::exists(path)) {
        warnings->push_back(set_dir + "/set.yaml names " + frame.file + ", which does not exist: skipped");
        continue;
      }
      SessionFrame f;
      f.set_id = id;
      f.kind = set.kind;
      f.camera = camera;
      f.file = normal_name(rel_dir / frame.file);
      f.path = path.string();
      f.bayer_pattern = frame.bayer_pattern;
      frames.push_back(std::move(f));
    }
  }
  return frames;
}

void detect_session_frames(std::vector<SessionFrame>* frames, const RigConfig& rig, const CornerCache* cache,
                           const std::function<void(int done, int total)>& progress) {
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  const int total = static_cast<int>(frames->size());
  tbb::parallel_for(0, total, [&](int k) {
    SessionFrame& f = (*frames)[static_cast<size_t>(k)];
    f.detection = detect_board_in_file(f.path, rig_detector_options(rig, f.camera, f.kind), f.bayer_pattern,
                                       cache, &f.readable);
    const int n = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(n, total);
    }
  });
}

std::string board_frame_numbering_problem(const cv::Mat& gray, const std::vector<cv::Point2f>& corners,
                                          int cols, int rows, Side side) {
  // board_detector.h: a front camera sees +x turned towards +y clockwise on screen (positive in
  // image coordinates, y down), a back camera counter-clockwise.
  const cv::Point2f x = corners[static_cast<size_t>(cols - 1)] - corners[0];
  const cv::Point2f y = corners[static_cast<size_t>(corner_id(0, rows - 1, cols))] - corners[0];
  const double turn = static_cast<double>(x.x) * y.y - static_cast<double>(x.y) * y.x;
  const bool clockwise = turn > 0;
  if (clockwise != (side == Side::kFront)) {
    return std::string("the ids run ") + (clockwise ? "clockwise" : "counter-clockwise") +
           " (+x towards +y) in the image, a " + to_string(side) + " camera sees the board frame " +
           (side == Side::kFront ? "clockwise" : "counter-clockwise, mirrored") +
           ": the grid is numbered mirrored (width and height index swapped or one of them reversed)";
  }
  if (!board_orientation_problem(cols, rows).empty()) return "";
  double black = 0, white = 0;
  square_means(gray, corners, cols, rows, &black, &white);
  if (black >= white) {
    return "the squares the ids call black (square (0, 0) beyond corner 0 towards +x, +y) are lighter "
           "(mean " +
           fixed_decimals(black, 0) + ") than those they call white (mean " + fixed_decimals(white, 0) +
           "): the grid is numbered from the opposite corner (turned by a half turn)";
  }
  return "";
}

void read_session_corners(std::vector<SessionFrame>* frames, const std::string& session_dir,
                          const RigConfig& rig, const std::string& vnl_path) {
  const int cols = rig.board.cols, rows = rig.board.rows;
  const size_t n = static_cast<size_t>(cols) * static_cast<size_t>(rows);
  const std::vector<VnlEntry> entries = load_corners_vnl(vnl_path, cols, rows);
  const fs::path session(session_dir);
  std::map<std::string, size_t> by_file;
  for (size_t k = 0; k < frames->size(); ++k) {
    (*frames)[k].detection = BoardDetection{};
    (*frames)[k].detection.reason = "not in " + vnl_path;
    (*frames)[k].detection.method = "corners.vnl";
    by_file[(*frames)[k].file] = k;
  }

  std::map<size_t, const VnlEntry*> taken;  // frame index -> its entry
  for (const VnlEntry& e : entries) {
    fs::path name(e.filename);
    if (name.is_absolute()) name = name.lexically_relative(fs::absolute(session));
    const auto it = by_file.find(normal_name(name));
    if (it == by_file.end()) {
      throw FormatError(vnl_path, e.line, e.filename,
                        e.filename + " is not an image of the session " + session.string() +
                            " (rows name a set's image by its path relative to the session directory, e.g. " +
                            (frames->empty() ? std::string("sets/000001/cam1.png") : (*frames)[0].file) +
                            ")");
    }
    if (const auto seen = taken.find(it->second); seen != taken.end()) {
      throw FormatError(
          vnl_path, e.line, e.filename,
          e.filename + " is named again (first at line " + std::to_string(seen->second->line) + ")");
    }
    taken[it->second] = &e;
  }

  std::vector<std::string> problems(frames->size());
  std::vector<size_t> order;
  for (const auto& [k, e] : taken) order.push_back(k);
  tbb::parallel_for(size_t{0}, order.size(), [&](size_t o) {
    const size_t k = order[o];
    SessionFrame& f = (*frames)[k];
    const VnlEntry& e = *taken.at(k);
    BoardDetection& d = f.detection;
    d.reason.clear();
    const std::string where = vnl_path + ":" + std::to_string(e.line);
    if (e.corners.empty()) {
      d.reason = "no detection in " + where;
      return;
    }
    const auto ignored = std::count(e.levels.begin(), e.levels.end(), -1);
    if (ignored > 0) {
      d.reason = std::to_string(ignored) + " of " + std::to_string(n) + " corners marked '-' in " + where +
                 " (a view is used whole or not at all)";
      return;
    }
    if (f.kind == SetKind::kGlobal) {
      const LoadedImage img = load_image(f.path);
      cv::Mat gray;
      try {
        if (img.error.empty()) gray = to_gray8(img.image, f.bayer_pattern);
      } catch (const std::invalid_argument& err) {
        d.reason = err.what();
      }
      if (gray.empty()) {
        f.readable = false;
        if (d.reason.empty()) d.reason = img.error;
        return;
      }
      const std::string problem = board_frame_numbering_problem(
          gray, e.corners, cols, rows, rig.cameras[static_cast<size_t>(f.camera)].side);
      if (!problem.empty()) {
        problems[k] = e.filename + " (camera " + rig.cameras[static_cast<size_t>(f.camera)].name + ", " +
                      to_string(rig.cameras[static_cast<size_t>(f.camera)].side) + ", global set " +
                      std::to_string(f.set_id) + "): " + problem +
                      "; a global set needs every view numbered in the board frame (docs/detection.md)";
        return;
      }
    }
    d.found = true;
    d.corners = e.corners;
    d.orientation_unique = f.kind == SetKind::kGlobal && board_orientation_problem(cols, rows).empty();
  });
  // The first offending row of the file.
  const VnlEntry* first = nullptr;
  std::string problem;
  for (size_t k = 0; k < frames->size(); ++k) {
    if (problems[k].empty() || (first && first->line < taken.at(k)->line)) continue;
    first = taken.at(k);
    problem = problems[k];
  }
  if (first) throw FormatError(vnl_path, first->line, first->filename, problem);
}

}  // namespace rigcal
