#include "guidance_panel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "app.h"
#include "camera_tile.h"

namespace rigcal::app {
namespace {

const ImVec4 kWaitingColour(1.0f, 0.8f, 0.3f, 1.0f);
const ImVec4 kFailedColour(1.0f, 0.35f, 0.35f, 1.0f);

std::string figure(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string figure(const std::optional<double>& v) { return v ? figure(*v) : std::string("-"); }

// A 1 sigma coloured by its target (none: plain text; no solution yet: "-").
void sigma_cell(double sigma, const std::optional<double>& target, bool solved) {
  if (!solved) {
    ImGui::TextDisabled("-");
  } else if (!target) {
    ImGui::TextUnformatted(figure(sigma).c_str());
  } else {
    ImGui::TextColored(within(sigma, target) ? kMetColour : kNotMetColour, "%s", figure(sigma).c_str());
  }
}

void parameter_line(const char* name, const char* unit, const std::optional<EstimatedParameter>& p,
                    bool solved) {
  if (!p) {
    ImGui::TextDisabled("%s: fixed (not estimated)", name);
    return;
  }
  if (!solved) {
    ImGui::TextDisabled("%s: estimated, no solution yet", name);
    return;
  }
  const ImVec4 c = !p->target ? ImGui::GetStyle().Colors[ImGuiCol_Text] : p->met ? kMetColour : kNotMetColour;
  char value[64];
  std::snprintf(value, sizeof value, "%.6g%s%s", p->value, *unit ? " " : "", unit);
  ImGui::TextColored(c, "%s = %s +/- %s%s%s", name, value, figure(p->sigma).c_str(),
                     p->target ? ("  (target " + figure(*p->target) + ")").c_str() : "",
                     p->target ? (p->met ? "  met" : "  NOT met") : "");
}

// A small log-scale plot of one figure over the updates, with its target as a dashed line.
void draw_trend(const char* title, const std::vector<GuidancePoint>& history,
                std::optional<double> SigmaFigures::*member, const std::optional<double>& target,
                ImVec2 size) {
  std::vector<std::pair<int, double>> points;
  for (std::size_t k = 0; k < history.size(); ++k) {
    const std::optional<double>& v = history[k].sigma.*member;
    if (v && *v > 0) points.emplace_back(static_cast<int>(k), *v);
  }
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const ImVec2 p1(p0.x + size.x, p0.y + size.y);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(p0, p1, IM_COL32(20, 22, 30, 255));
  dl->AddRect(p0, p1, IM_COL32(90, 90, 110, 255));
  std::string label = title;
  if (!points.empty()) label += "  " + figure(points.back().second);
  if (target) label += "  (target " + figure(*target) + ")";
  dl->AddText(ImVec2(p0.x + 4, p0.y + 2), IM_COL32(210, 210, 210, 255), label.c_str());
  if (!points.empty()) {
    double lo = points.front().second;
    double hi = lo;
    for (const auto& [k, v] : points) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (target && *target > 0) {
      lo = std::min(lo, *target);
      hi = std::max(hi, *target);
    }
    double llo = std::log10(lo);
    double lhi = std::log10(hi);
    if (lhi - llo < 0.3) {
      const double mid = 0.5 * (llo + lhi);
      llo = mid - 0.15;
      lhi = mid + 0.15;
    }
    const float top = p0.y + ImGui::GetTextLineHeight() + 6;
    const float bottom = p1.y - 4;
    const float left = p0.x + 6;
    const float right = p1.x - 6;
    const int last = std::max(1, static_cast<int>(history.size()) - 1);
    const auto at = [&](int k, double v) {
      const double f = (std::log10(v) - llo) / (lhi - llo);
      return ImVec2(left + (right - left) * static_cast<float>(k) / static_cast<float>(last),
                    bottom - (bottom - top) * static_cast<float>(f));
    };
    if (target && *target > 0) {
      const float y = at(0, *target).y;
      const ImU32 c = ImGui::ColorConvertFloat4ToU32(kMetColour);
      for (float x = left; x < right; x += 8)
        dl->AddLine(ImVec2(x, y), ImVec2(std::min(x + 4, right), y), c, 1.0f);
    }
    const ImU32 line = target && points.back().second > *target
                           ? ImGui::ColorConvertFloat4ToU32(kNotMetColour)
                           : IM_COL32(120, 180, 255, 255);
    for (std::size_t k = 0; k < points.size(); ++k) {
      const ImVec2 q = at(points[k].first, points[k].second);
      if (k > 0) dl->AddLine(at(points[k - 1].first, points[k - 1].second), q, line, 2.0f);
      dl->AddCircleFilled(q, 2.5f, line);
    }
  } else {
    dl->AddText(ImVec2(p0.x + 4, p0.y + 4 + ImGui::GetTextLineHeight()), IM_COL32(130, 130, 130, 255),
                "not estimated yet");
  }
  ImGui::Dummy(size);
}

void predicted_line(const PoseSuggestionView& s) {
  std::string text = "after it:";
  const auto add = [&](const char* name, const std::optional<double>& v, const char* unit) {
    if (v) text += std::string("  ") + name + " " + figure(*v) + unit;
  };
  add("position", s.predicted.position_mm, " mm");
  add("orientation", s.predicted.orientation_deg, " deg");
  add("n", s.predicted.index, "");
  add("focal", s.predicted.focal_px, " px");
  add("principal", s.predicted.principal_px, " px");
  ImGui::TextWrapped("%s", text.c_str());
  if (s.predicted_enough) {
    ImGui::SameLine();
    ImGui::TextColored(kMetColour, "(enough after it)");
  }
}

void draw_auto_capture(App& app) {
  const AutoCaptureView& a = app.auto_capture();
  if (!a.known) {
    ImGui::TextDisabled("auto-capture: the daemon reports no auto-capture state");
    return;
  }
  const AutoCaptureStatus& s = a.status;
  if (!s.enabled) {
    ImGui::TextDisabled("auto-capture off");
  } else {
    const bool intrinsic = s.kind == AutoCaptureKind::kIntrinsic;
    const ImVec4 c = s.state == "still" || s.state == "captured" ? kMetColour : kWaitingColour;
    ImGui::TextColored(c, "auto-capture %s%s: %s", intrinsic ? "intrinsic " : "global",
                       intrinsic ? s.camera.c_str() : "", s.state.c_str());
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyle().Colors[ImGuiCol_TextDisabled]);
    ImGui::TextWrapped(
        "a set is taken when the board is still %.1f s (corners within %.1f px) and %g mm or %g deg "
        "from every set",
        s.still_s, s.still_px, s.min_distance_mm, s.min_distance_deg);
    ImGui::PopStyleColor();
  }
  if (!s.message.empty()) ImGui::TextWrapped("%s", s.message.c_str());
  if (a.announcements > 0) ImGui::TextColored(kMetColour, "last: %s", a.announcement.c_str());
}

// The update's state, its size, and the verdict against the targets.
void draw_verdict(const Guidance& g, bool solved) {
  switch (g.state) {
    case GuidanceState::kWaiting:
      ImGui::TextColored(kWaitingColour, "waiting: %s",
                         g.message.empty() ? "not enough sets yet" : g.message.c_str());
      break;
    case GuidanceState::kFailed:
      ImGui::TextColored(kFailedColour, "live solve failed: %s", g.message.c_str());
      break;
    case GuidanceState::kRejected:
      // The solution failed the quality gate: its figures are not shown, the reason is.
      ImGui::PushStyleColor(ImGuiCol_Text, kFailedColour);
      ImGui::TextWrapped("%s", g.rejection.c_str());
      ImGui::PopStyleColor();
      if (!g.suspect_sets.empty())
        ImGui::TextDisabled("the sets named are marked in the set list, where they can be deleted");
      break;
    case GuidanceState::kSolving:
      ImGui::TextColored(kWaitingColour, "solving... (the figures below are of the previous update)");
      break;
    case GuidanceState::kSolved:
      break;
  }
  ImGui::Text("%s from %d global + %d intrinsic sets",
              g.state == GuidanceState::kSolved     ? "live estimate"
              : g.state == GuidanceState::kRejected ? "rejected estimate"
                                                    : "last estimate",
              g.global_sets, g.intrinsic_sets);
  ImGui::SameLine();
  ImGui::TextDisabled("rms %.3g px, update %.0f ms", g.rms_px, g.solve_ms);

  if (g.state == GuidanceState::kRejected) return;
  if (!g.suspect_sets.empty()) {
    std::string ids;
    for (int id : g.suspect_sets) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    ImGui::TextColored(kWaitingColour, "taken out as inconsistent: set%s %s",
                       g.suspect_sets.size() > 1 ? "s" : "", ids.c_str());
  }
  if (!g.has_targets) {
    ImGui::TextDisabled("no targets in the rig file (quality.target_sigma_*)");
  } else if (!solved) {
    ImGui::TextColored(kNotMetColour, "NOT YET: no solution yet");
  } else if (g.enough) {
    ImGui::TextColored(kMetColour, "ENOUGH: every target is met");
  } else {
    ImGui::TextColored(kNotMetColour, "NOT YET");
    ImGui::SameLine();
    ImGui::TextWrapped("held back by %s", g.limiting.empty() ? "(not said)" : g.limiting.c_str());
  }
}

// 1 sigma per camera: pose (the master defines the frame) and intrinsics, against the targets.
void draw_sigma_table(const Guidance& g, bool solved) {
  const ImGuiTableFlags flags =
      ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp;
  if (g.cameras.empty() || !ImGui::BeginTable("sigma", 6, flags)) return;
  ImGui::TableSetupColumn("1 sigma");
  ImGui::TableSetupColumn("position mm");
  ImGui::TableSetupColumn("orient. deg");
  ImGui::TableSetupColumn("focal px");
  ImGui::TableSetupColumn("principal px");
  ImGui::TableSetupColumn("");
  ImGui::TableHeadersRow();
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  ImGui::TextDisabled("target");
  for (const std::optional<double>* t :
       {&g.targets.position_mm, &g.targets.orientation_deg, &g.targets.focal_px, &g.targets.principal_px}) {
    ImGui::TableNextColumn();
    ImGui::TextDisabled("%s", *t ? ("<= " + figure(**t)).c_str() : "none");
  }
  ImGui::TableNextColumn();
  for (const GuidanceCamera& c : g.cameras) {
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::Text("%s%s", c.name.c_str(), c.master ? " (master)" : "");
    ImGui::TableNextColumn();
    if (c.master) {
      ImGui::TextDisabled("frame");
    } else {
      sigma_cell(c.position_mm, g.targets.position_mm, solved);
    }
    ImGui::TableNextColumn();
    if (c.master) {
      ImGui::TextDisabled("frame");
    } else {
      sigma_cell(c.orientation_deg, g.targets.orientation_deg, solved);
    }
    ImGui::TableNextColumn();
    sigma_cell(c.focal_px, g.targets.focal_px, solved);
    ImGui::TableNextColumn();
    sigma_cell(c.principal_px, g.targets.principal_px, solved);
    ImGui::TableNextColumn();
    if (g.has_targets && solved) {
      ImGui::TextColored(c.met ? kMetColour : kNotMetColour, "%s", c.met ? "met" : "NOT met");
    }
  }
  ImGui::EndTable();
}

// The worst camera's figures over the updates, two plots a row.
void draw_trends(const Guidance& g) {
  if (g.history.empty()) return;
  const GuidancePoint& first = g.history.front();
  const GuidancePoint& last = g.history.back();
  ImGui::TextDisabled("trend over %zu updates (%d..%d sets, worst camera, log scale; dashed: target)",
                      g.history.size(), first.global_sets + first.intrinsic_sets,
                      last.global_sets + last.intrinsic_sets);
  const float w = (ImGui::GetContentRegionAvail().x - ImGui::GetStyle().ItemSpacing.x) * 0.5f;
  const ImVec2 size(w, 70);
  draw_trend("position mm", g.history, &SigmaFigures::position_mm, g.targets.position_mm, size);
  ImGui::SameLine();
  draw_trend("orientation deg", g.history, &SigmaFigures::orientation_deg, g.targets.orientation_deg, size);
  draw_trend("focal px", g.history, &SigmaFigures::focal_px, g.targets.focal_px, size);
  ImGui::SameLine();
  draw_trend("principal px", g.history, &SigmaFigures::principal_px, g.targets.principal_px, size);
  if (g.index) draw_trend("n", g.history, &SigmaFigures::index, g.targets.index, size);
}

// The next pose (drawn as the outline on the tiles) with what it is predicted to give, and the
// intrinsic poses of the cameras not selected.
void draw_suggestions(App& app, const Guidance& g) {
  const PoseSuggestionView* s = app.suggestion();
  const ImVec4 outline = ImGui::ColorConvertU32ToFloat4(kSuggestionColour);
  if (s) {
    ImGui::TextColored(outline, "Next pose%s%s: the outline on the tiles",
                       s->intrinsic ? " for intrinsics of " : "", s->intrinsic ? s->camera.c_str() : "");
    predicted_line(*s);
  } else if (app.capture_state().mode == CaptureMode::kIntrinsic) {
    ImGui::TextDisabled("no intrinsic pose suggested for the camera selected");
  } else {
    ImGui::TextDisabled("no pose suggested yet (after a first solution)");
  }
  bool listed = false;
  for (const PoseSuggestionView& i : g.intrinsic_suggestions) {
    if (&i == s) continue;
    if (!listed)
      ImGui::TextDisabled("intrinsic poses (capture mode intrinsic, select the camera to see its outline):");
    listed = true;
    ImGui::TextDisabled("  %s: focal %s px, principal %s px after it", i.camera.c_str(),
                        figure(i.predicted.focal_px).c_str(), figure(i.predicted.principal_px).c_str());
  }
}

}  // namespace

void draw_guidance_panel(App& app) {
  const GuidanceView& view = app.guidance();
  if (!view.error.empty()) ImGui::TextColored(kFailedColour, "unreadable guidance: %s", view.error.c_str());
  if (!view.received) {
    ImGui::TextDisabled(app.client().connected()
                            ? "no guidance from the daemon yet (it publishes it after a set)"
                            : "daemon not connected");
    draw_auto_capture(app);
    return;
  }
  const Guidance& g = view.guidance;
  const bool solved = has_figures(g);
  draw_verdict(g, solved);
  if (g.state != GuidanceState::kRejected) {
    draw_sigma_table(g, solved);
    parameter_line("n", "", g.index, solved);
    parameter_line("d", "mm", g.thickness_mm, solved);
  }
  draw_trends(g);
  ImGui::Separator();
  draw_suggestions(app, g);
  ImGui::Separator();
  draw_auto_capture(app);
}

}  // namespace rigcal::app
