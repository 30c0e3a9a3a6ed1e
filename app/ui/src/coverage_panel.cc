#include "coverage_panel.h"

#include <imgui.h>

#include <algorithm>

#include "app.h"

namespace rigcal::app {
namespace {

ImU32 heat_colour(float v) {  // 0 -> dark blue, 1 -> yellow
  const float r = std::clamp(v * 2.0f, 0.0f, 1.0f);
  const float g = std::clamp(v * 1.5f - 0.2f, 0.0f, 1.0f);
  const float b = std::clamp(0.5f - v, 0.0f, 0.5f);
  return IM_COL32(static_cast<int>(r * 255), static_cast<int>(g * 255), static_cast<int>(b * 255 + 40), 255);
}

void draw_heat_map(const CameraCoverage& c, float width) {
  const int gr = c.heat.rows;
  const int gc = c.heat.cols;
  if (gr == 0 || gc == 0) return;
  const float aspect =
      c.image_size.width > 0 ? static_cast<float>(c.image_size.height) / c.image_size.width : 0.8f;
  const ImVec2 size(width, width * aspect);
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  int max_count = 1;
  for (int y = 0; y < gr; ++y) {
    for (int x = 0; x < gc; ++x) max_count = std::max(max_count, c.heat.at<int>(y, x));
  }
  const float cw = size.x / static_cast<float>(gc);
  const float ch = size.y / static_cast<float>(gr);
  for (int y = 0; y < gr; ++y) {
    for (int x = 0; x < gc; ++x) {
      const int count = c.heat.at<int>(y, x);
      const ImVec2 a(p0.x + static_cast<float>(x) * cw, p0.y + static_cast<float>(y) * ch);
      const ImU32 col =
          count == 0 ? IM_COL32(25, 25, 35, 255) : heat_colour(static_cast<float>(count) / max_count);
      dl->AddRectFilled(a, ImVec2(a.x + cw - 1, a.y + ch - 1), col);
    }
  }
  ImGui::Dummy(size);
  if (ImGui::IsItemHovered()) {
    const ImVec2 m = ImGui::GetIO().MousePos;
    const int x = std::clamp(static_cast<int>((m.x - p0.x) / cw), 0, gc - 1);
    const int y = std::clamp(static_cast<int>((m.y - p0.y) / ch), 0, gr - 1);
    ImGui::SetTooltip("%d corner(s) in this cell", c.heat.at<int>(y, x));
  }
}

}  // namespace

void draw_coverage_panel(App& app) {
  const RigCoverage& cov = app.coverage();
  const CoverageThresholds& t = app.thresholds();
  ImGui::TextColored(cov.ready ? ImVec4(0.3f, 1, 0.3f, 1) : ImVec4(1, 0.6f, 0.2f, 1), "%s",
                     cov.ready ? "READY to calibrate" : "NOT READY");
  ImGui::SameLine();
  ImGui::Text("complete global sets: %d / %d", cov.complete_global_sets, t.min_global_sets);
  for (const std::string& m : cov.missing) ImGui::BulletText("%s", m.c_str());
  ImGui::Separator();
  ImGui::BeginChild("coverage_cams", ImVec2(0, 0), false);
  const float w = std::min(260.0f, ImGui::GetContentRegionAvail().x * 0.45f);
  for (const CameraCoverage& c : cov.cameras) {
    ImGui::PushID(c.camera.c_str());
    ImGui::BeginGroup();
    draw_heat_map(c, w);
    ImGui::EndGroup();
    ImGui::SameLine();
    ImGui::BeginGroup();
    ImGui::TextColored(c.ready ? ImVec4(0.3f, 1, 0.3f, 1) : ImVec4(1, 0.6f, 0.2f, 1), "%s  %s",
                       c.camera.c_str(), c.ready ? "ready" : "not ready");
    ImGui::Text("views: %d global, %d intrinsic (need %d)", c.global_views, c.intrinsic_views,
                t.min_intrinsic_views);
    ImGui::Text("intrinsic cells: %.0f%% (need %.0f%%)", c.intrinsic_cell_fraction * 100,
                t.min_cell_fraction * 100);
    ImGui::Text("tilt: %.0f .. %.0f deg, sd %.1f (span need %.0f)", c.tilt_min_deg, c.tilt_max_deg,
                c.tilt_std_deg, t.min_tilt_range_deg);
    ImGui::PushTextWrapPos(0.0f);
    for (const std::string& m : c.missing) ImGui::TextDisabled("- %s", m.c_str());
    ImGui::PopTextWrapPos();
    ImGui::EndGroup();
    ImGui::Separator();
    ImGui::PopID();
  }
  ImGui::EndChild();
}

}  // namespace rigcal::app
