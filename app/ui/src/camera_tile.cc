#include "camera_tile.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "app.h"

namespace rigcal::app {
namespace {

void draw_arrow(ImDrawList* dl, ImVec2 from, ImVec2 to, ImU32 colour, const char* label) {
  const float dx = to.x - from.x;
  const float dy = to.y - from.y;
  const float len = std::sqrt(dx * dx + dy * dy);
  if (len < 1.0f) return;
  const float ux = dx / len;
  const float uy = dy / len;
  const float head = std::min(12.0f, len * 0.4f);
  const ImVec2 base(to.x - ux * head, to.y - uy * head);
  dl->AddLine(from, base, colour, 3.0f);
  dl->AddTriangleFilled(to, ImVec2(base.x - uy * head * 0.5f, base.y + ux * head * 0.5f),
                        ImVec2(base.x + uy * head * 0.5f, base.y - ux * head * 0.5f), colour);
  dl->AddText(ImVec2(to.x + ux * 6.0f - 4.0f, to.y + uy * 6.0f - 7.0f), colour, label);
}

// The suggested pose's outline (full-resolution pixels) over the preview, its corner 0 marked,
// with what it is predicted to give.
void draw_suggestion(ImDrawList* dl, const PoseSuggestionView& s, const std::string& camera, ImVec2 p0,
                     ImVec2 p1, float tile_scale, double preview_scale) {
  const auto it = s.outline.find(camera);
  if (it == s.outline.end() || it->second.size() < 3 || preview_scale <= 0) return;
  // full = (preview + 0.5) * scale - 0.5 (docs/protocol.md); preview pixel k spans [k, k+1) on the tile.
  const auto to_screen = [&](const cv::Point2d& f) {
    return ImVec2(p0.x + static_cast<float>((f.x + 0.5) / preview_scale) * tile_scale,
                  p0.y + static_cast<float>((f.y + 0.5) / preview_scale) * tile_scale);
  };
  std::vector<ImVec2> points;
  for (const cv::Point2d& f : it->second) points.push_back(to_screen(f));
  dl->PushClipRect(p0, p1, true);
  dl->AddPolyline(points.data(), static_cast<int>(points.size()), kSuggestionColour, ImDrawFlags_Closed,
                  3.0f);
  dl->AddCircleFilled(points[0], 6.0f, kSuggestionColour);
  dl->PopClipRect();
  std::string caption = s.intrinsic ? "next intrinsic pose" : "next pose";
  if (s.predicted.position_mm && !s.intrinsic) {
    char b[64];
    std::snprintf(b, sizeof b, ": %.3g mm", *s.predicted.position_mm);
    caption += b;
  } else if (s.predicted.focal_px) {
    char b[64];
    std::snprintf(b, sizeof b, ": focal %.3g px", *s.predicted.focal_px);
    caption += b;
  }
  const ImVec2 size = ImGui::CalcTextSize(caption.c_str());
  const ImVec2 at(p1.x - size.x - 10, p0.y + 8);
  dl->AddRectFilled(ImVec2(at.x - 4, at.y - 2), ImVec2(p1.x - 6, at.y + size.y + 2), IM_COL32(0, 0, 0, 190));
  dl->AddText(at, kSuggestionColour, caption.c_str());
}

const CameraState* find_state(const DaemonStatus& status, const std::string& name) {
  for (const CameraState& c : status.cameras) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

}  // namespace

void draw_camera_tiles(App& app) {
  const auto& cameras = app.rig().cameras;
  if (cameras.empty()) return;
  const int n = static_cast<int>(cameras.size());
  const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + cols - 1) / cols;
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const ImGuiStyle& style = ImGui::GetStyle();
  const ImVec2 size(
      (avail.x - style.ItemSpacing.x * static_cast<float>(cols - 1)) / static_cast<float>(cols),
      (avail.y - style.ItemSpacing.y * static_cast<float>(rows - 1)) / static_cast<float>(rows));
  for (int k = 0; k < n; ++k) {
    if (k % cols != 0) ImGui::SameLine();
    draw_camera_tile(app, cameras[static_cast<std::size_t>(k)], size);
  }
}

void draw_camera_tile(App& app, const CameraConfig& camera, ImVec2 size) {
  ImGui::BeginChild(("tile:" + camera.name).c_str(), size, true, ImGuiWindowFlags_NoScrollbar);
  CameraView& view = app.view(camera.name);
  const CameraState* state = find_state(app.status(), camera.name);
  const bool connected = state && state->connected && app.client().connected();
  {
    const ImVec2 p = ImGui::GetCursorScreenPos();
    const float r = ImGui::GetTextLineHeight() * 0.35f;
    ImGui::GetWindowDrawList()->AddCircleFilled(
        ImVec2(p.x + r, p.y + ImGui::GetTextLineHeight() * 0.5f), r,
        connected ? IM_COL32(60, 230, 60, 255) : IM_COL32(230, 60, 60, 255));
    ImGui::Dummy(ImVec2(2 * r + 2, ImGui::GetTextLineHeight()));
    ImGui::SameLine();
  }
  ImGui::Text("%s  (%s%s)", camera.name.c_str(), to_string(camera.side),
              camera.name == app.rig().master ? ", master" : "");
  ImGui::SameLine();
  ImGui::TextDisabled("cam %.1f fps  preview %.1f fps", state ? state->fps : 0.0,
                      app.feed().fps(camera.name));

  const float controls_h = ImGui::GetFrameHeightWithSpacing() * 2.0f + 4.0f;
  const ImVec2 area(ImGui::GetContentRegionAvail().x, ImGui::GetContentRegionAvail().y - controls_h);
  const Texture* tex = app.textures().find(camera.name);
  const ImVec2 top_left = ImGui::GetCursorScreenPos();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  if (tex && area.x > 4 && area.y > 4) {
    const float s =
        std::min(area.x / static_cast<float>(tex->width), area.y / static_cast<float>(tex->height));
    const ImVec2 img(static_cast<float>(tex->width) * s, static_cast<float>(tex->height) * s);
    const ImVec2 p0(top_left.x + (area.x - img.x) * 0.5f, top_left.y);
    const ImVec2 p1(p0.x + img.x, p0.y + img.y);
    dl->AddImage(imgui_id(*tex), p0, p1);
    app.tile_rects()[camera.name] = {p0, p1};
    const auto to_screen = [&](cv::Point2f p) {
      return ImVec2(p0.x + (p.x + 0.5f) * s, p0.y + (p.y + 0.5f) * s);
    };
    const auto& det = view.slot.frame.detection;
    const int cols = app.rig().board.cols;
    const int rows = app.rig().board.rows;
    if (det && det->found) {
      for (const cv::Point2f& c : det->corners) dl->AddCircleFilled(to_screen(c), 2.5f, kFoundColour);
      const std::size_t last_row = static_cast<std::size_t>((rows - 1) * cols);
      if (det->corners.size() == static_cast<std::size_t>(cols * rows) && cols > 1 && rows > 1) {
        const ImVec2 o = to_screen(det->corners[0]);
        draw_arrow(dl, o, to_screen(det->corners[static_cast<std::size_t>(cols - 1)]), kAxisIColour, "i");
        draw_arrow(dl, o, to_screen(det->corners[last_row]), kAxisJColour, "j");
        dl->AddCircle(o, 8.0f, kOriginColour, 0, 3.0f);
        dl->AddText(ImVec2(o.x - 18.0f, o.y - 18.0f), kOriginColour, "0");
      }
      dl->AddRect(p0, p1, kFoundColour, 0.0f, 0, 3.0f);
    } else {
      if (det) {
        for (const cv::Point2f& c : det->corners) dl->AddCircleFilled(to_screen(c), 2.0f, kNotFoundColour);
      }
      dl->AddRect(p0, p1, kNotFoundColour, 0.0f, 0, 3.0f);
      const std::string reason =
          det ? (det->reason.empty() ? "board not found" : det->reason) : "no detection yet";
      const ImVec2 text = ImGui::CalcTextSize(reason.c_str());
      dl->AddRectFilled(ImVec2(p0.x + 6, p0.y + 6), ImVec2(p0.x + 14 + text.x, p0.y + 10 + text.y),
                        IM_COL32(0, 0, 0, 190));
      dl->AddText(ImVec2(p0.x + 10, p0.y + 8), kNotFoundColour, reason.c_str());
    }
    if (const PoseSuggestionView* suggestion = app.suggestion()) {
      draw_suggestion(dl, *suggestion, camera.name, p0, p1, s, view.slot.frame.scale);
    }
  } else {
    const char* what = app.client().connected() ? "waiting for preview..." : "daemon not connected";
    dl->AddText(ImVec2(top_left.x + 10, top_left.y + 10), IM_COL32(200, 200, 200, 255), what);
  }
  ImGui::Dummy(area);

  ImGui::PushItemWidth(ImGui::GetContentRegionAvail().x * 0.6f);
  ImGui::PushID(camera.name.c_str());
  if (!view.controls_synced) ImGui::BeginDisabled();
  ImGui::SliderFloat("exposure (us)", &view.exposure_us, 10.0f, 1000000.0f, "%.0f",
                     ImGuiSliderFlags_Logarithmic);
  if (ImGui::IsItemDeactivatedAfterEdit()) app.set_feature(camera.name, "exposure_us", view.exposure_us);
  ImGui::SliderFloat("gain (dB)", &view.gain_db, 0.0f, 48.0f, "%.1f");
  if (ImGui::IsItemDeactivatedAfterEdit()) app.set_feature(camera.name, "gain_db", view.gain_db);
  if (!view.controls_synced) ImGui::EndDisabled();
  if (!view.feature_message.empty()) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", view.feature_message.c_str());
  }
  ImGui::PopID();
  ImGui::PopItemWidth();
  ImGui::EndChild();
}

}  // namespace rigcal::app
