#include "rigcal/calib/solve/quality_gate.h"

#include <algorithm>
#include <sstream>
#include <utility>

namespace rigcal {
namespace {

constexpr int kMinConsistentViews = 3;
constexpr std::size_t kWorstSetsNamed = 5;

void add_set(std::vector<int>* sets, int set) {
  if (std::find(sets->begin(), sets->end(), set) == sets->end()) sets->push_back(set);
}

void add_camera(std::vector<std::string>* cameras, const std::string& name) {
  if (std::find(cameras->begin(), cameras->end(), name) == cameras->end()) cameras->push_back(name);
}

// The sets whose RMS exceeds the bound, worst first (at most kWorstSetsNamed), as "7 (140 px), 12 (90 px)".
std::string worst_sets(const RigSolution& solution, double max_rms_px, QualityVerdict* verdict) {
  std::vector<std::pair<double, int>> over;
  for (std::size_t s = 0; s < solution.per_set.size() && s < solution.state.set_ids.size(); ++s) {
    if (solution.per_set[s].rms_px > max_rms_px)
      over.emplace_back(solution.per_set[s].rms_px, solution.state.set_ids[s]);
  }
  std::sort(over.rbegin(), over.rend());
  std::ostringstream out;
  out.precision(3);
  for (std::size_t i = 0; i < over.size() && i < kWorstSetsNamed; ++i) {
    out << (i ? ", " : "") << over[i].second << " (" << over[i].first << " px)";
    add_set(&verdict->sets, over[i].second);
  }
  return out.str();
}

// The first failure of the gate, in the header's order, into verdict->reason.
void first_failure(const RigProblem& problem, const RigSolution& solution, const QualityConfig& quality,
                   QualityVerdict* verdict) {
  std::ostringstream why;
  why.precision(4);
  if (!solution.camera_moves.empty()) {
    for (std::size_t i = 0; i < solution.camera_moves.size(); ++i) {
      const CameraMove& m = solution.camera_moves[i];
      why << (i ? "; " : "") << describe_camera_move(problem, m);
      add_set(&verdict->sets, m.last_set_before);
      add_set(&verdict->sets, m.first_set_after);
      add_camera(&verdict->cameras, problem.cameras[m.camera].name);
    }
    const std::size_t others = problem.cameras.size() - 1;
    if (others >= 2 && solution.camera_moves.size() == others &&
        std::all_of(solution.camera_moves.begin(), solution.camera_moves.end(), [&](const CameraMove& m) {
          return m.first_set_after == solution.camera_moves[0].first_set_after;
        })) {
      why << ": every camera moved at once relative to the master " << problem.cameras[problem.master].name
          << ", so the master probably moved";
    }
    why << "; calibrate the sets of one position (rigcal-run --sets)";
  } else if (static_cast<int>(solution.state.set_ids.size()) < quality.min_global_sets) {
    why << solution.state.set_ids.size() << " global sets solved, the rig file's quality.min_global_sets is "
        << quality.min_global_sets;
  } else if (!solution.converged) {
    why << "the bundle adjustment did not converge (" << solution.iterations << " iterations)";
    const std::string sets = worst_sets(solution, quality.max_rms_px, verdict);
    if (!sets.empty()) why << "; the worst sets: " << sets;
  } else if (solution.index.estimated &&
             (solution.index.value < kMinPhysicalIndex || solution.index.value > kMaxPhysicalIndex)) {
    why << "the estimated refractive index n = " << solution.index.value << " lies outside "
        << kMinPhysicalIndex << "-" << kMaxPhysicalIndex << ", where glass is: the solve diverged";
    const std::string sets = worst_sets(solution, quality.max_rms_px, verdict);
    if (!sets.empty()) why << "; the worst sets: " << sets;
  } else if (solution.overall.rms_px > quality.max_rms_px) {
    why << "overall RMS " << solution.overall.rms_px << " px exceeds quality.max_rms_px "
        << quality.max_rms_px;
    const std::string sets = worst_sets(solution, quality.max_rms_px, verdict);
    if (!sets.empty()) why << "; the worst sets: " << sets;
  } else {
    for (std::size_t c = 0; c < problem.cameras.size() && c < solution.per_camera.size(); ++c) {
      if (solution.per_camera[c].rms_px > quality.max_rms_px) {
        why << "camera " << problem.cameras[c].name << " RMS " << solution.per_camera[c].rms_px
            << " px exceeds quality.max_rms_px " << quality.max_rms_px;
        add_camera(&verdict->cameras, problem.cameras[c].name);
        break;
      }
    }
  }
  if (why.tellp() == 0) {
    std::vector<int> views(problem.cameras.size(), 0), rejected(problem.cameras.size(), 0);
    for (const RigObservation& o : problem.observations) {
      if (solution.state.set_position(o.set) >= 0) ++views[static_cast<std::size_t>(o.camera)];
    }
    for (const RejectedView& v : solution.rejected_views) {
      if (!v.intrinsic) ++rejected[static_cast<std::size_t>(v.camera)];
    }
    for (std::size_t c = 0; c < problem.cameras.size(); ++c) {
      if (rejected[c] > 0 && views[c] - rejected[c] < kMinConsistentViews) {
        why << "camera " << problem.cameras[c].name << " keeps " << views[c] - rejected[c]
            << " consistent global views of " << views[c] << " (" << kMinConsistentViews
            << " needed): retake the sets of the views taken out";
        add_camera(&verdict->cameras, problem.cameras[c].name);
        for (const RejectedView& v : solution.rejected_views) {
          if (!v.intrinsic && v.camera == static_cast<int>(c)) add_set(&verdict->sets, v.set);
        }
        break;
      }
    }
  }
  verdict->reason = why.str();
}

}  // namespace

QualityVerdict check_rig_quality(const RigProblem& problem, const RigSolution& solution,
                                 const QualityConfig& quality) {
  QualityVerdict verdict;
  first_failure(problem, solution, quality, &verdict);
  verdict.ok = verdict.reason.empty();
  if (!verdict.ok) {
    for (const RejectedView& v : solution.rejected_views) add_set(&verdict.sets, v.set);
  }
  std::sort(verdict.sets.begin(), verdict.sets.end());
  return verdict;
}

}  // namespace rigcal
