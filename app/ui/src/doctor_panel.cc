#include "doctor_panel.h"

#include <imgui.h>

#include "app.h"

namespace rigcal::app {
namespace {

ImVec4 level_colour(const std::string& level) {
  if (level == "error") return ImVec4(1, 0.35f, 0.35f, 1);
  if (level == "warning") return ImVec4(1, 0.7f, 0.3f, 1);
  return ImVec4(0.4f, 1, 0.4f, 1);
}

const char* area_title(const std::string& area) {
  if (area == "usb") return "USB3";
  if (area == "gige") return "GigE";
  if (area == "camera") return "Cameras";
  if (area == "host") return "Host";
  return area.c_str();
}

}  // namespace

void draw_doctor_panel(App& app) {
  const DoctorState& d = app.doctor();
  static bool problems_only = false;
  const bool can = app.client().connected() && !d.in_flight;
  if (!can) ImGui::BeginDisabled();
  if (ImGui::Button("Run doctor", ImVec2(140, 0))) app.run_doctor();
  if (!can) ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::Checkbox("problems only", &problems_only);
  ImGui::SameLine();
  if (d.in_flight) {
    ImGui::TextColored(ImVec4(1, 1, 0.4f, 1), "checking (a frame from every camera)...");
  } else if (!d.error.empty()) {
    ImGui::TextColored(level_colour("error"), "no report: %s", d.error.c_str());
  } else if (d.has_result) {
    const ImVec4 c = level_colour(d.result.errors > 0 ? "error" : d.result.warnings > 0 ? "warning" : "ok");
    ImGui::TextColored(c, "%d errors, %d warnings", d.result.errors, d.result.warnings);
    ImGui::SameLine();
    ImGui::TextDisabled("at %s", d.made_at.c_str());
  } else {
    ImGui::TextDisabled("USB ports, GigE interfaces, each camera and the host (rigcal-doctor)");
  }
  if (!d.has_result) return;

  ImGui::BeginChild("doctor_list", ImVec2(0, 0), false);
  ImGui::PushTextWrapPos(0.0f);
  std::string area;
  for (const DoctorCheck& c : d.result.checks) {
    if (problems_only && c.level == "ok") continue;
    if (c.area != area) {
      area = c.area;
      ImGui::Separator();
      ImGui::TextUnformatted(area_title(area));
    }
    ImGui::TextColored(level_colour(c.level), "%-7s", c.level.c_str());
    ImGui::SameLine();
    ImGui::Text("%s  %s: %s", c.subject.c_str(), c.check.c_str(), c.message.c_str());
    if (!c.fix.empty()) {
      ImGui::Indent();
      ImGui::TextDisabled("-> %s", c.fix.c_str());
      ImGui::Unindent();
    }
  }
  ImGui::PopTextWrapPos();
  ImGui::EndChild();
}

}  // namespace rigcal::app
