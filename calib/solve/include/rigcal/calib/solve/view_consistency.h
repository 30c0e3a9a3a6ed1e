#pragma once
// Views that contradict the rest, found before the corner-outlier rounds and taken out whole.
//
// A view is one camera in one set. A frame from another trigger, or a board that moved during the
// exposure, puts every corner of a view off by the same few (or many) pixels: too few corners per
// corner to look like an outlier, too many for the corner rounds, which then start from a solution
// the view has pulled and throw away good corners of its camera instead (a 4-camera session lost 40 %
// of one camera's corners that way). So the views are screened first, at a view-level robust
// solution (rig_calibration.cc: each view's residual block under a Cauchy loss on its RMS, which a
// view of consistent corners does not feel and an inconsistent one cannot pull), by this test:
//
//   a view is inconsistent when  m_v > max_ratio * m_c  (and m_v > min_px),
//
// m_v the median of its corners' residual norms, m_c the median over all its camera's views of
// the same kind (global or intrinsic). Medians, so that a few bad corners of an otherwise good view
// leave it to the corner rounds, and per camera, so that a blurrier camera is judged against itself.
// Under Gaussian pixel noise m_v / m_c is 1 within a few percent for a board's ~100 corners; 3 is
// far outside that and inside what a wrong frame does (tens of pixels).
//
// Each rejected global view is then fitted alone (set_pose_fit.h) to say why: a view that fits one
// board pose well, but not the pose the other cameras of its set agree on, is a frame of another
// moment (another trigger); one that fits no board pose is a wrong detection or a board that moved
// during the exposure.

#include <string>
#include <vector>

#include "rigcal/calib/solve/rig_problem.h"

namespace rigcal {

struct RejectedView {
  int set = 0;
  int camera = 0;
  bool intrinsic = false;
  int corners = 0;
  double rms_px = 0;      // of its corners' residual norms at the robust solution
  double median_px = 0;   // their median: what the test compares
  double typical_px = 0;  // the median over its camera's views of the same kind
  // Global views: the RMS with the board's pose fitted to this view alone, and how far that board
  // lies from the set's (the largest displacement of the board's four outer corners, mm); -1 when
  // not computed (intrinsic views, or a set no other camera saw).
  double fit_rms_px = -1;
  double disagreement_mm = -1;
  std::string reason;  // "set 5 cam3: ...: a frame of another trigger?"
};

struct ViewConsistencyOptions {
  double max_ratio = 3.0;
  double min_px = 0.05;  // below this a view is never inconsistent (noise-free simulations)
  // A camera with more inconsistent views than this share keeps them, with a warning: a camera
  // that moved or a lens model that does not fit is not a few bad views.
  double max_share = 1.0 / 3.0;
};

struct ViewScreen {
  std::vector<RejectedView> rejected;  // by (intrinsic, set, camera)
  std::vector<std::string> warnings;
  // Per problem.observations / problem.intrinsic_observations entry: taken out.
  std::vector<bool> global_rejected;
  std::vector<bool> intrinsic_rejected;
};

// `state`: the view-level robust solution. `spared`: cameras none of whose views may be rejected
// (one that moved: its views disagree because of the move, which camera_move_detection.h names).
// Intrinsic views are screened when `intrinsic_views` (they take part in the solve).
ViewScreen screen_views(const RigProblem& problem, const RigState& state, bool model_refraction,
                        bool intrinsic_views, const std::vector<int>& spared,
                        const ViewConsistencyOptions& options);

}  // namespace rigcal
