#include "rigcal/acquire/guidance_message.h"

#include <algorithm>

namespace rigcal {

namespace {

// A target of the rig file: none where 0.
std::optional<double> target_of(double target) {
  return target > 0 ? std::optional<double>(target) : std::nullopt;
}

protocol::BoardPose board_pose(const Pose& p) {
  protocol::BoardPose m;
  for (int i = 0; i < 3; ++i) {
    m.R[static_cast<std::size_t>(i)] = {p.R(i, 0), p.R(i, 1), p.R(i, 2)};
  }
  m.t_mm = {p.t.x(), p.t.y(), p.t.z()};
  return m;
}

}  // namespace

protocol::SigmaFigures worst_figures(const LiveUncertainty& u) {
  double position_mm = 0, orientation_deg = 0, focal_px = 0, principal_px = 0;
  for (const LiveCameraSigma& c : u.cameras) {
    position_mm = std::max(position_mm, c.position_mm);
    orientation_deg = std::max(orientation_deg, c.orientation_deg);
    focal_px = std::max(focal_px, c.focal_px);
    principal_px = std::max(principal_px, c.principal_px);
  }
  return {position_mm, orientation_deg,
          u.index_estimated ? std::optional<double>(u.index_sigma) : std::nullopt, focal_px, principal_px};
}

protocol::Guidance guidance_message(const LiveUncertainty& u, const RigConfig& rig) {
  const QualityConfig& q = rig.quality;
  // The sigma of a solution the gate rejected describe nothing: none of them may read as met.
  const bool trusted = u.state != LiveState::kRejected;
  protocol::Guidance g;
  g.state = to_string(u.state);
  g.message = u.message;
  g.suspect_sets = u.suspect_sets;
  std::sort(g.suspect_sets.begin(), g.suspect_sets.end());
  g.suspect_sets.erase(std::unique(g.suspect_sets.begin(), g.suspect_sets.end()), g.suspect_sets.end());
  g.suspect_cameras = u.suspect_cameras;
  g.global_sets = u.global_sets;
  g.intrinsic_sets = u.intrinsic_sets;
  g.rms_px = u.rms_px;
  g.solve_ms = u.solve_ms;
  if (u.index_estimated) {
    g.index = protocol::GuidanceParameter{
        u.index, u.index_sigma, target_of(q.target_sigma_index),
        trusted && (q.target_sigma_index <= 0 || u.index_sigma <= q.target_sigma_index)};
  }
  if (u.thickness_estimated) {
    g.thickness_mm = protocol::GuidanceParameter{u.thickness_mm, u.thickness_sigma_mm, std::nullopt, trusted};
  }
  g.targets = {target_of(q.target_sigma_mm), target_of(q.target_sigma_deg), target_of(q.target_sigma_index),
               target_of(q.target_sigma_focal_px), target_of(q.target_sigma_principal_px)};
  for (const LiveCameraSigma& c : u.cameras) {
    g.cameras.push_back(
        {c.name, c.master, c.position_mm, c.orientation_deg, c.focal_px, c.principal_px, trusted && c.met});
  }
  g.has_targets = q.has_targets();
  g.enough = trusted && u.enough;
  g.limiting = trusted ? u.limiting : std::string();
  return g;
}

protocol::Suggestion suggestion_message(const PoseSuggestion& s, const RigConfig& rig) {
  const LiveUncertainty& p = s.predicted;
  protocol::Suggestion m;
  m.kind = s.intrinsic ? "intrinsic" : "global";
  if (s.intrinsic && s.camera >= 0 && s.camera < static_cast<int>(rig.cameras.size())) {
    m.camera = rig.cameras[static_cast<std::size_t>(s.camera)].name;
  }
  if (s.intrinsic && s.camera >= 0 && s.camera < static_cast<int>(p.cameras.size())) {
    const LiveCameraSigma& c = p.cameras[static_cast<std::size_t>(s.camera)];
    m.predicted.sigma = {c.position_mm, c.orientation_deg,
                         p.index_estimated ? std::optional<double>(p.index_sigma) : std::nullopt, c.focal_px,
                         c.principal_px};
  } else {
    m.predicted.sigma = worst_figures(p);
  }
  m.predicted.enough = p.enough;
  for (std::size_t c = 0; c < s.outline.size() && c < rig.cameras.size(); ++c) {
    if (s.outline[c].empty()) continue;
    std::vector<std::array<double, 2>>& corners = m.outline[rig.cameras[c].name];
    for (const Eigen::Vector2d& x : s.outline[c]) corners.push_back({x.x(), x.y()});
  }
  m.pose = board_pose(s.board_pose);
  return m;
}

}  // namespace rigcal
