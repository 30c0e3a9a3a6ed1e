#include "rigcal/calib/solve/intrinsics_initialization.h"

#include <algorithm>
#include <sstream>

#include "rigcal/calib/formats/string_join.h"
#include "rigcal/calib/solve/rig_initialization.h"

namespace rigcal {

const char* to_string(IntrinsicsStart start) {
  switch (start) {
    case IntrinsicsStart::kZhangDirect:
      return "zhang";
    case IntrinsicsStart::kZhangRefracted:
      return "zhang-refracted";
    case IntrinsicsStart::kFromRig:
      return "rig";
  }
  return "unknown";
}

namespace {

// Zhang needs 6 points a view (zhang_calibration.h).
constexpr std::size_t kMinZhangPoints = 6;

void add_views(const RigProblem& problem, const std::vector<RigObservation>& observations, int camera,
               std::vector<PlanarView>* views) {
  for (const RigObservation& obs : observations) {
    if (obs.camera != camera || obs.ids.size() < kMinZhangPoints) continue;
    PlanarView v;
    for (std::size_t k = 0; k < obs.ids.size(); ++k) {
      v.board.push_back(problem.board.corner(obs.ids[k]));
      v.pixels.push_back(obs.pixels[k]);
    }
    views->push_back(std::move(v));
  }
}

}  // namespace

std::vector<CameraIntrinsicsStart> initialize_intrinsics(const RigProblem& problem,
                                                         const IntrinsicsInitOptions& options) {
  const int num_cameras = static_cast<int>(problem.cameras.size());
  std::vector<CameraIntrinsicsStart> out(static_cast<std::size_t>(num_cameras));
  std::vector<bool> determined(static_cast<std::size_t>(num_cameras), false);
  std::vector<std::vector<std::string>> why_not(static_cast<std::size_t>(num_cameras));
  for (int k = 0; k < num_cameras; ++k) {
    const RigCamera& cam = problem.cameras[static_cast<std::size_t>(k)];
    const bool direct_global = cam.side == Side::kFront || !(problem.glass.thickness_mm > 0);
    std::vector<PlanarView> direct;
    add_views(problem, problem.intrinsic_observations, k, &direct);
    const std::size_t intrinsic_views = direct.size();
    if (direct_global) add_views(problem, problem.observations, k, &direct);
    std::vector<PlanarView> refracted;
    if (!direct_global) add_views(problem, problem.observations, k, &refracted);

    ZhangOptions zo = options.zhang;
    zo.camera = cam.name;
    auto attempt = [&](const std::vector<PlanarView>& views, IntrinsicsStart how) {
      if (static_cast<int>(views.size()) < options.min_views) {
        why_not[k].push_back(std::to_string(views.size()) +
                             (how == IntrinsicsStart::kZhangDirect ? " direct" : " refracted") + " views");
        return false;
      }
      try {
        const ZhangResult z = calibrate_zhang(views, cam.intrinsics.width, cam.intrinsics.height, zo);
        const double rel = z.sigma[kFx] / z.intrinsics.p[kFx];
        if (!(rel <= options.max_relative_focal_sigma)) {
          std::ostringstream msg;
          msg.precision(3);
          msg << "Zhang on " << views.size() << " views gave f = " << z.intrinsics.p[kFx]
              << " px with 1 sigma " << 100 * rel << " %";
          why_not[k].push_back(msg.str());
          return false;
        }
        CameraIntrinsicsStart& s = out[static_cast<std::size_t>(k)];
        s.intrinsics = z.intrinsics;
        s.how = how;
        s.views = static_cast<int>(views.size());
        s.intrinsic_views = how == IntrinsicsStart::kZhangDirect ? static_cast<int>(intrinsic_views) : 0;
        s.rms_px = z.rms_px;
        std::ostringstream note;
        note.precision(4);
        note << "camera " << cam.name << ": intrinsics started from Zhang on ";
        if (how == IntrinsicsStart::kZhangDirect) {
          note << intrinsic_views << " intrinsic-set views";
          if (views.size() > intrinsic_views)
            note << " and " << views.size() - intrinsic_views << " global views";
        } else {
          note << views.size()
               << " refracted global views (refraction taken as distortion until the joint solve)";
        }
        note << ", f = " << z.intrinsics.p[kFx] << " px";
        s.note = note.str();
        return true;
      } catch (const CalibrationInputError& e) {
        why_not[k].push_back(e.what());
        return false;
      }
    };
    determined[static_cast<std::size_t>(k)] =
        attempt(direct, IntrinsicsStart::kZhangDirect) ||
        (!direct_global && attempt(refracted, IntrinsicsStart::kZhangRefracted));
  }

  for (int k = 0; k < num_cameras; ++k) {
    if (determined[static_cast<std::size_t>(k)]) continue;
    const RigCamera& cam = problem.cameras[static_cast<std::size_t>(k)];
    std::vector<double> fx, fy;
    std::vector<std::string> donors;
    for (int j = 0; j < num_cameras; ++j) {
      const RigCamera& other = problem.cameras[static_cast<std::size_t>(j)];
      if (!determined[static_cast<std::size_t>(j)] || other.intrinsics.width != cam.intrinsics.width ||
          other.intrinsics.height != cam.intrinsics.height) {
        continue;
      }
      fx.push_back(out[static_cast<std::size_t>(j)].intrinsics.p[kFx]);
      fy.push_back(out[static_cast<std::size_t>(j)].intrinsics.p[kFy]);
      donors.push_back(other.name);
    }
    if (fx.empty()) {
      throw CalibrationInputError(
          "camera " + cam.name + ": no start for its intrinsics (" + join(why_not[k], "; ") +
          ") and no other camera of its image size " + std::to_string(cam.intrinsics.width) + "x" +
          std::to_string(cam.intrinsics.height) +
          " to take a focal length from; capture intrinsic sets or pass --intrinsics");
    }
    CameraIntrinsicsStart& s = out[static_cast<std::size_t>(k)];
    s.how = IntrinsicsStart::kFromRig;
    s.intrinsics.width = cam.intrinsics.width;
    s.intrinsics.height = cam.intrinsics.height;
    s.intrinsics.p = {};
    s.intrinsics.p[kFx] = median(fx);
    s.intrinsics.p[kFy] = options.zhang.lens.fix_aspect ? s.intrinsics.p[kFx] : median(fy);
    s.intrinsics.p[kCx] = 0.5 * (cam.intrinsics.width - 1);
    s.intrinsics.p[kCy] = 0.5 * (cam.intrinsics.height - 1);
    std::ostringstream note;
    note.precision(4);
    note << "camera " << cam.name << ": intrinsics started from the rig (" << join(why_not[k], "; ")
         << "): f = " << s.intrinsics.p[kFx] << " px, the median of " << join(donors)
         << ", principal point at the image centre, no distortion; its pose from PnP, then solved jointly";
    s.note = note.str();
  }
  return out;
}

}  // namespace rigcal
