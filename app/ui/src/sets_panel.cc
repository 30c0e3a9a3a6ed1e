#include "sets_panel.h"

#include <imgui.h>

#include <string>
#include <vector>

#include "app.h"

namespace rigcal::app {
namespace {

constexpr float kThumbW = 96.0f;
const ImVec4 kSuspectColour(1.0f, 0.35f, 0.35f, 1.0f);

std::string id_list(const std::vector<int>& ids) {
  std::string out;
  for (int id : ids) out += (out.empty() ? "" : ", ") + std::to_string(id);
  return out;
}

// The sets a rejected live estimate names, to delete through the daemon's delete_set at once.
void draw_suspects(App& app) {
  const Guidance& g = app.guidance().guidance;
  if (!app.guidance().received || g.state != GuidanceState::kRejected || g.suspect_sets.empty()) return;
  const std::string ids = id_list(g.suspect_sets);
  ImGui::TextColored(kSuspectColour, "the live estimate is rejected; it names set%s %s",
                     g.suspect_sets.size() > 1 ? "s" : "", ids.c_str());
  ImGui::SameLine();
  if (ImGui::SmallButton("delete them")) ImGui::OpenPopup("Delete the suspect sets?");
  if (ImGui::BeginPopupModal("Delete the suspect sets?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::TextWrapped("%s", g.rejection.c_str());
    ImGui::Text("Delete set%s %s? They move to the session's trash/ and are no longer used.",
                g.suspect_sets.size() > 1 ? "s" : "", ids.c_str());
    if (ImGui::Button("Delete", ImVec2(120, 0))) {
      for (int id : g.suspect_sets) app.request_delete(id);
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(120, 0)) || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape)))
      ImGui::CloseCurrentPopup();
    ImGui::EndPopup();
  }
}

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
  draw_suspects(app);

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
    if (app.guidance().received && is_suspect(app.guidance().guidance, s.id)) {
      ImGui::SameLine();
      const bool rejected = app.guidance().guidance.state == GuidanceState::kRejected;
      ImGui::TextColored(kSuspectColour, "%s", rejected ? "SUSPECT" : "taken out");
      if (ImGui::IsItemHovered()) {
        ImGui::SetTooltip("%s", rejected ? app.guidance().guidance.rejection.c_str()
                                         : "the live solve took this set's views out as inconsistent");
      }
    }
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
      if (q.motion_px) {
        const double limit = app.rig().quality.max_motion_px;
        const bool moved = limit > 0 && *q.motion_px > limit;
        ImGui::TextColored(moved ? kSuspectColour : ImGui::GetStyle().Colors[ImGuiCol_TextDisabled],
                           "motion %.2f px", *q.motion_px);
        if (ImGui::IsItemHovered()) {
          ImGui::SetTooltip("corners moved %.2f px between the last two previews before the set%s",
                            *q.motion_px, moved ? " (above quality.max_motion_px: taken with force)" : "");
        }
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
