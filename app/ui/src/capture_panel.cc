#include "capture_panel.h"

#include <imgui.h>

#include "app.h"

namespace rigcal::app {

void draw_capture_panel(App& app) {
  CaptureState& cs = app.capture_state();
  ImGui::Text("Capture");
  ImGui::SameLine();
  int mode = cs.mode == CaptureMode::kGlobal ? 0 : 1;
  ImGui::RadioButton("global set", &mode, 0);
  ImGui::SameLine();
  ImGui::RadioButton("intrinsic set of", &mode, 1);
  cs.mode = mode == 0 ? CaptureMode::kGlobal : CaptureMode::kIntrinsic;
  ImGui::SameLine();
  const auto& cameras = app.rig().cameras;
  ImGui::SetNextItemWidth(120);
  const char* preview =
      cameras.empty() ? "" : cameras[static_cast<std::size_t>(cs.intrinsic_camera)].name.c_str();
  if (ImGui::BeginCombo("##intrinsic_camera", preview)) {
    for (int i = 0; i < static_cast<int>(cameras.size()); ++i) {
      if (ImGui::Selectable(cameras[static_cast<std::size_t>(i)].name.c_str(), i == cs.intrinsic_camera)) {
        cs.intrinsic_camera = i;
        cs.mode = CaptureMode::kIntrinsic;
      }
    }
    ImGui::EndCombo();
  }

  const bool can = app.client().connected() && !cs.in_flight;
  if (!can) ImGui::BeginDisabled();
  const char* label =
      cs.mode == CaptureMode::kGlobal ? "Capture global set  [space]" : "Capture intrinsic set  [space]";
  if (ImGui::Button(label, ImVec2(260, 32))) app.capture();
  if (!can) ImGui::EndDisabled();
  ImGui::SameLine();
  if (cs.in_flight) {
    ImGui::TextColored(ImVec4(1, 1, 0.4f, 1), "capturing...");
  } else if (!cs.message.empty()) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextColored(cs.message_error ? ImVec4(1, 0.35f, 0.35f, 1) : ImVec4(0.4f, 1, 0.4f, 1), "%s",
                       cs.message.c_str());
    ImGui::PopTextWrapPos();
    // The daemon refused a moving board: storing it anyway is the operator's call, with its motion
    // recorded in set.yaml.
    if (cs.forceable && can && ImGui::Button("capture anyway (the board moved)")) app.capture(true);
  }

  // Auto-capture: the daemon captures by itself once the board is held still (docs/gui.md).
  const AutoCaptureView& ac = app.auto_capture();
  const bool can_toggle = app.client().connected() && ac.known && !ac.in_flight;
  bool enabled = ac.status.enabled;
  if (!can_toggle) ImGui::BeginDisabled();
  if (ImGui::Checkbox(
          cs.mode == CaptureMode::kGlobal ? "auto-capture global sets" : "auto-capture intrinsic sets",
          &enabled)) {
    app.set_auto_capture(enabled);
  }
  if (!can_toggle) ImGui::EndDisabled();
  ImGui::SameLine();
  if (!ac.error.empty()) {
    ImGui::TextColored(ImVec4(1, 0.35f, 0.35f, 1), "%s", ac.error.c_str());
  } else if (!ac.known) {
    ImGui::TextDisabled(app.client().connected() ? "(the daemon has no auto-capture)" : "");
  } else if (ac.status.enabled) {
    const bool intrinsic = ac.status.kind == AutoCaptureKind::kIntrinsic;
    ImGui::TextColored(ac.status.state == "still" ? ImVec4(0.4f, 1, 0.4f, 1) : ImVec4(1, 0.8f, 0.3f, 1),
                       "%s%s: %s", intrinsic ? "intrinsic " : "global",
                       intrinsic ? ac.status.camera.c_str() : "", ac.status.state.c_str());
    if (!ac.status.message.empty()) {
      ImGui::SameLine();
      ImGui::TextDisabled("%s", ac.status.message.c_str());
    }
  }
  if (app.status().valid && !app.status().rig_complete && cs.mode == CaptureMode::kGlobal) {
    ImGui::TextColored(ImVec4(1, 0.6f, 0.3f, 1),
                       "not every camera is connected: global capture will be refused");
  }
}

}  // namespace rigcal::app
