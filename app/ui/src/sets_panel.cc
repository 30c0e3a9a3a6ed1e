#include "sets_panel.h"

#include <imgui.h>

#include <string>

#include "app.h"

namespace rigcal::app {
namespace {

constexpr float kThumbW = 96.0f;

const FrameAnalysis* find_frame(const SetAnalysis* a, const std::string& camera) {
  if (!a) return nullptr;
  for (const FrameAnalysis& f : a->frames) {
    if (f.camera == camera) return &f;
  }
  return nullptr;
}

}  // namespace

void draw_sets_panel(App& app) {
  const auto& sets = app.sets();
  ImGui::Text("%d set(s) in %s", static_cast<int>(sets.size()),
              app.status().session.empty() ? "(no session yet)" : app.status().session.c_str());
  if (app.analyses_pending() > 0) {
    ImGui::SameLine();
    ImGui::TextDisabled("analysing %d...", app.analyses_pending());
  }
  if (!app.delete_message().empty()) ImGui::TextDisabled("%s", app.delete_message().c_str());

  ImGui::BeginChild("sets_list", ImVec2(0, 0), false);
  for (auto it = sets.rbegin(); it != sets.rend(); ++it) {
    const SetSummary& s = *it;
    const auto a_it = app.analyses().find(s.id);
    const SetAnalysis* a = a_it == app.analyses().end() ? nullptr : &a_it->second;
    ImGui::PushID(s.id);
    int found = 0;
    for (const FrameQuality& q : s.frames) found += q.has_quality && q.found;
    const bool all_found = found == static_cast<int>(s.frames.size()) && !s.frames.empty();
    ImGui::TextColored(all_found ? ImVec4(0.4f, 1, 0.4f, 1) : ImVec4(1, 0.7f, 0.3f, 1), "#%d", s.id);
    ImGui::SameLine();
    ImGui::Text("%s%s%s  %s  spread %.2f ms", s.kind.c_str(), s.camera.empty() ? "" : " ", s.camera.c_str(),
                s.created.c_str(), s.spread_ms);
    ImGui::SameLine(ImGui::GetContentRegionAvail().x - 50.0f + ImGui::GetCursorPosX() -
                    ImGui::GetStyle().ItemSpacing.x);
    if (ImGui::SmallButton("delete")) {
      app.pending_delete() = s.id;
      ImGui::OpenPopup("Delete set?");
    }
    if (ImGui::BeginPopupModal("Delete set?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
      const int id = app.pending_delete().value_or(s.id);
      ImGui::Text("Delete set %d? It moves to the session's trash/ and is no longer used.", id);
      if (ImGui::Button("Delete", ImVec2(120, 0))) {
        app.request_delete(id);
        app.pending_delete().reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::SameLine();
      if (ImGui::Button("Cancel", ImVec2(120, 0)) ||
          ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) {
        app.pending_delete().reset();
        ImGui::CloseCurrentPopup();
      }
      ImGui::EndPopup();
    }
    for (std::size_t k = 0; k < s.frames.size(); ++k) {
      const FrameQuality& q = s.frames[k];
      if (k > 0) ImGui::SameLine();
      ImGui::BeginGroup();
      const Texture* tex = app.textures().find("set:" + std::to_string(s.id) + ":" + q.camera);
      if (tex) {
        ImGui::Image(imgui_id(*tex), ImVec2(kThumbW, kThumbW * static_cast<float>(tex->height) /
                                                         static_cast<float>(tex->width)));
      } else {
        ImGui::Dummy(ImVec2(kThumbW, kThumbW * 0.75f));
      }
      const FrameAnalysis* f = find_frame(a, q.camera);
      const ImVec4 colour =
          (q.has_quality ? q.found : f && f->found) ? ImVec4(0.4f, 1, 0.4f, 1) : ImVec4(1, 0.4f, 0.4f, 1);
      if (q.has_quality) {
        ImGui::TextColored(colour, "%s %d/%d", q.camera.c_str(), q.corners, q.expected);
      } else {
        ImGui::TextColored(colour, "%s", q.camera.c_str());
      }
      if (f && f->found) {
        ImGui::TextDisabled("tilt %.0f  edge %.1f", f->tilt_deg, f->sharpness);
      } else if (f) {
        ImGui::TextDisabled("%.22s", f->reason.c_str());
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", f->reason.c_str());
      }
      ImGui::EndGroup();
    }
    if (a && !a->error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", a->error.c_str());
    ImGui::Separator();
    ImGui::PopID();
  }
  ImGui::EndChild();
}

}  // namespace rigcal::app
