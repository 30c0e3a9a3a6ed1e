// A session's PNGs decoded on one thread by cv::imdecode (libpng and zlib) and by rigcal's
// decode_png (libdeflate), from memory: thread CPU time per image, median and mean over the
// images, best of --repeats runs each (the figures in docs/detection.md, "Image loading"). Checks
// that both give the same pixels. Without --session it renders one global set of the paper's rig
// (four 2592x2048 frames).
//
//   png_decoder_bench [--session DIR] [--images N] [--repeats R] [--work DIR]

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/detect/png_decoder.h"
#include "rigcal/calib/formats/session.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/thread_cpu_time.h"

namespace {

namespace fs = std::filesystem;

// Best of `repeats` thread CPU times of f, in ms.
double best_ms(int repeats, const std::function<void()>& f) {
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = rigcal::test::thread_cpu_ms();
    f();
    best = std::min(best, rigcal::test::thread_cpu_ms() - t0);
  }
  return best;
}

void print(const char* name, std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  std::printf("  %-32s median %6.1f ms  mean %6.1f ms  (%zu images)\n", name, ms[ms.size() / 2],
              std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size()), ms.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"png_decoder_bench: cv::imdecode against rigcal's decode_png, one thread"};
  std::string session, work = (fs::temp_directory_path() / "png_decoder_bench").string();
  int images = 0, repeats = 3;
  app.add_option("--session", session, "A session whose PNGs to decode (default: render one set)");
  app.add_option("--images", images, "At most this many of its images (0: all)");
  app.add_option("--repeats", repeats, "Runs per image and decoder; the fastest counts");
  app.add_option("--work", work, "Scratch directory for the rendered set (replaced)");
  CLI11_PARSE(app, argc, argv);

  if (session.empty()) {
    fs::remove_all(work);
    rigcal::SimSessionOptions sim;
    sim.rig_path = std::string(RIGCAL_SOURCE_DIR) + "/config/paper-rig.yaml";
    sim.out_dir = (fs::path(work) / "session").string();
    sim.global_sets = 1;
    sim.intrinsic_sets = 0;
    rigcal::render_session(sim);
    session = sim.out_dir;
  }
  std::vector<std::string> files;
  for (int id : rigcal::list_set_ids(session)) {
    const fs::path set_dir = fs::path(session) / "sets" / rigcal::set_dir_name(id);
    for (const rigcal::FrameRecord& f : rigcal::load_set_record(set_dir.string()).frames) {
      if (images > 0 && static_cast<int>(files.size()) == images) break;
      rigcal::LoadedImage file = rigcal::read_image_file((set_dir / f.file).string());
      if (!file.error.empty()) {
        std::fprintf(stderr, "png_decoder_bench: %s: %s\n", (set_dir / f.file).c_str(), file.error.c_str());
        return 2;
      }
      files.push_back(std::move(file.bytes));
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "png_decoder_bench: no images in %s\n", session.c_str());
    return 2;
  }

  std::vector<double> opencv_ms, ours_ms;
  double megapixels = 0;
  for (const std::string& f : files) {
    const auto* data = reinterpret_cast<const unsigned char*>(f.data());
    const cv::Mat buffer(1, static_cast<int>(f.size()), CV_8U, const_cast<unsigned char*>(data));
    cv::Mat theirs;
    rigcal::PngDecoding ours;
    opencv_ms.push_back(best_ms(repeats, [&] { theirs = cv::imdecode(buffer, cv::IMREAD_UNCHANGED); }));
    ours_ms.push_back(best_ms(repeats, [&] { ours = rigcal::decode_png(data, f.size()); }));
    if (ours.status != rigcal::PngDecoding::Status::kDecoded || ours.image.type() != theirs.type() ||
        ours.image.size() != theirs.size() ||
        std::memcmp(ours.image.data, theirs.data, theirs.total() * theirs.elemSize()) != 0) {
      std::fprintf(stderr, "png_decoder_bench: decode_png differs from cv::imdecode: %s\n",
                   ours.reason.c_str());
      return 1;
    }
    megapixels += static_cast<double>(theirs.total()) / 1e6;
  }
  std::printf("%zu PNGs of %s, %.1f Mpixel each, thread CPU per image (best of %d):\n", files.size(),
              session.c_str(), megapixels / static_cast<double>(files.size()), repeats);
  print("cv::imdecode (libpng + zlib)", opencv_ms);
  print("decode_png (libdeflate)", ours_ms);
  return 0;
}
