// rigcal-run's whole pipeline against merely decoding the session's images, the floor any
// calibration of stored PNGs has: renders (or takes) a session, decodes every PNG of it with the
// thread count the pipeline gets, once with cv::imread (libpng and zlib) and once with rigcal's
// load_image (the pipeline's own reader, libdeflate for rigcal's PNGs), then runs the pipeline
// exactly as rigcal-run does (detection without a cache, intrinsics, initialisation, the global
// solve with covariance, calibration.yaml, the report and the exports), and prints the wall
// times, the pipeline's ratio to each decoding and its time per stage. The ratio to cv::imread's
// decoding is issue 30's measure (target 1.2); the one to load_image's is what the pipeline adds
// to its own decoding.
//
//   rigcal_run_bench [--rig config/paper-rig.yaml] [--session DIR] [--threads N] [--work DIR]

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/pipeline/calibration_pipeline.h"
#include "rigcal/calib/sim/sim_session.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::vector<std::string> session_images(const std::string& session_dir) {
  std::vector<std::string> paths;
  for (int id : rigcal::list_set_ids(session_dir)) {
    const fs::path set_dir = fs::path(session_dir) / "sets" / rigcal::set_dir_name(id);
    for (const rigcal::FrameRecord& f : rigcal::load_set_record(set_dir.string()).frames) {
      paths.push_back((set_dir / f.file).string());
    }
  }
  return paths;
}

// Wall time to read and decode every image with `threads` workers, by cv::imread or by rigcal's
// load_image; the decoded pixels are counted so the work cannot be skipped.
double decode_all(const std::vector<std::string>& paths, int threads, bool rigcal, long long* pixels) {
  std::atomic<long long> count{0};
  const auto t0 = Clock::now();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(0, static_cast<int>(paths.size()), [&](int k) {
      const cv::Mat m =
          rigcal ? rigcal::load_image(paths[k]).image : cv::imread(paths[k], cv::IMREAD_UNCHANGED);
      count += static_cast<long long>(m.total());
    });
  });
  *pixels = count;
  return seconds_since(t0);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rigcal_run_bench: rigcal-run's wall time against decoding the same images"};
  std::string rig = std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml";
  std::string session;
  std::string work = (fs::temp_directory_path() / "rigcal_run_bench").string();
  int threads = tbb::this_task_arena::max_concurrency();
  int global_sets = 20, intrinsic_sets = 15;
  app.add_option("--rig", rig, "Rig file to render when no --session is given");
  app.add_option("--session", session, "An existing session to calibrate instead of rendering one");
  app.add_option("--work", work, "Scratch directory (replaced)");
  app.add_option("--threads", threads, "Worker threads for both the decoding and the pipeline");
  app.add_option("--sets", global_sets, "Global sets to render");
  app.add_option("--intrinsic-sets", intrinsic_sets, "Intrinsic sets per camera to render");
  CLI11_PARSE(app, argc, argv);

  fs::remove_all(work);
  fs::create_directories(work);
  if (session.empty()) {
    rigcal::SimSessionOptions sim;
    sim.rig_path = rig;
    sim.out_dir = (fs::path(work) / "session").string();
    sim.global_sets = global_sets;
    sim.intrinsic_sets = intrinsic_sets;
    sim.threads = threads;
    const auto t0 = Clock::now();
    rigcal::render_session(sim);
    std::printf("rendered %s (%d global + %d intrinsic sets per camera) in %.1f s\n", sim.out_dir.c_str(),
                global_sets, intrinsic_sets, seconds_since(t0));
    session = sim.out_dir;
  }

  const std::vector<std::string> images = session_images(session);
  long long pixels = 0;
  decode_all(images, threads, false, &pixels);  // warms the page cache for the timed runs
  const double decode_s = decode_all(images, threads, false, &pixels);
  std::printf("decode:     %zu images, %.1f Mpixel, %.2f s with %d threads (%.1f ms per image per thread)\n",
              images.size(), pixels / 1e6, decode_s, threads, 1e3 * decode_s * threads / images.size());
  decode_all(images, threads, true, &pixels);  // the decoder's per-thread buffers, as the pipeline has them
  const double own_decode_s = decode_all(images, threads, true, &pixels);
  std::printf("decode (rigcal's load_image): %.2f s with %d threads (%.1f ms per image per thread)\n",
              own_decode_s, threads, 1e3 * own_decode_s * threads / images.size());

  rigcal::PipelineOptions options;
  options.session_dir = session;
  options.out_dir = (fs::path(work) / "calibration").string();
  options.threads = threads;
  std::map<std::string, double> stage_s;
  std::vector<std::string> order;
  std::string current;
  auto mark = Clock::now();
  options.progress = [&](const rigcal::PipelineProgress& p) {
    if (p.stage == current) return;
    if (!current.empty()) stage_s[current] += seconds_since(mark);
    if (!stage_s.count(p.stage)) order.push_back(p.stage);
    stage_s[p.stage] += 0;
    current = p.stage;
    mark = Clock::now();
  };
  const auto t0 = Clock::now();
  const rigcal::PipelineResult result = rigcal::run_calibration_pipeline(options);
  const double run_s = seconds_since(t0);
  if (!current.empty()) stage_s[current] += seconds_since(mark);

  std::printf("rigcal-run: %.2f s with %d threads (RMS %.4f px, %zu global sets)\n", run_s, threads,
              result.calibration.residuals.rms_px, result.calibration.sets.size());
  for (const std::string& s : order) std::printf("  %-10s %.2f s\n", s.c_str(), stage_s[s]);
  std::printf("ratio rigcal-run / decode: %.2f (cv::imread; target <= 1.2)\n", run_s / decode_s);
  std::printf("ratio rigcal-run / decode (rigcal's load_image): %.2f\n", run_s / own_decode_s);
  return 0;
}
