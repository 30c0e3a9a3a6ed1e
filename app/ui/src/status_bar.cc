#include "status_bar.h"

#include <imgui.h>

#include <chrono>

#include "app.h"

namespace rigcal::app {

void draw_status_bar(App& app) {
  ImGui::Separator();
  const ControlClient& client = app.client();
  const DaemonStatus& st = app.status();
  if (client.connected()) {
    ImGui::TextColored(ImVec4(0.3f, 1, 0.3f, 1), "daemon connected");
    ImGui::SameLine();
    ImGui::TextDisabled("%s  rig %s  trigger %s  sets %d  next id %d%s", client.socket_path().c_str(),
                        st.rig.c_str(), st.trigger_mode.c_str(), st.sets, st.next_set_id,
                        st.capturing ? "  capturing" : "");
  } else {
    ImGui::TextColored(ImVec4(1, 0.35f, 0.35f, 1), "daemon not connected, retrying: %s",
                       client.last_error().c_str());
  }
  ImGui::SameLine(ImGui::GetWindowContentRegionMax().x - 150.0f);
  ImGui::Text("UI %.0f fps", app.ui_fps());
  bool first = true;
  for (const CameraState& c : st.cameras) {
    if (!first) ImGui::SameLine(0, 24);
    first = false;
    ImGui::TextColored(c.connected ? ImVec4(0.3f, 1, 0.3f, 1) : ImVec4(1, 0.35f, 0.35f, 1), "%s",
                       c.name.c_str());
    ImGui::SameLine();
    ImGui::Text("%s %.1f fps, dropped %llu", c.connected ? "on" : "OFF", c.fps,
                static_cast<unsigned long long>(c.failed + c.missing));
    if (!c.last_error.empty() && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", c.last_error.c_str());
  }
  // Every auto-capture is announced here for a while (and in the log, and in the capture panel).
  const AutoCaptureView& ac = app.auto_capture();
  if (ac.announcements > 0 && std::chrono::steady_clock::now() - ac.announced_at < std::chrono::seconds(15)) {
    ImGui::SameLine(0, 24);
    ImGui::TextColored(ImVec4(0.4f, 1, 0.4f, 1), "%s", ac.announcement.c_str());
  }
  const std::string preview_error = app.feed().last_error();
  if (!preview_error.empty()) {
    ImGui::SameLine(0, 24);
    ImGui::TextColored(ImVec4(1, 0.6f, 0.2f, 1), "%s", preview_error.c_str());
  }
}

}  // namespace rigcal::app
