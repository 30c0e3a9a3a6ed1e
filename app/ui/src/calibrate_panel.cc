#include "calibrate_panel.h"

#include <imgui.h>
#include <spawn.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "app.h"

extern char** environ;

namespace rigcal::app {
namespace {

// Opens a report or export with the desktop's viewer, without waiting for it.
void open_path(const std::string& path) {
  pid_t pid = 0;
  char* const argv[] = {const_cast<char*>("xdg-open"), const_cast<char*>(path.c_str()), nullptr};
  // main() ignores SIGCHLD, so the child is reaped without a wait here.
  posix_spawnp(&pid, "xdg-open", nullptr, nullptr, argv, environ);
}

void path_row(const char* what, const std::string& path) {
  ImGui::PushID(path.c_str());
  ImGui::TextDisabled("%s", what);
  ImGui::SameLine();
  ImGui::TextUnformatted(path.c_str());
  ImGui::SameLine();
  if (ImGui::SmallButton("copy")) ImGui::SetClipboardText(path.c_str());
  ImGui::SameLine();
  if (ImGui::SmallButton("open")) open_path(path);
  ImGui::PopID();
}

void draw_scatter(const CameraResiduals& r, float size, float range) {
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(p0, ImVec2(p0.x + size, p0.y + size), IM_COL32(20, 20, 28, 255));
  const ImVec2 c(p0.x + size * 0.5f, p0.y + size * 0.5f);
  dl->AddLine(ImVec2(p0.x, c.y), ImVec2(p0.x + size, c.y), IM_COL32(90, 90, 90, 255));
  dl->AddLine(ImVec2(c.x, p0.y), ImVec2(c.x, p0.y + size), IM_COL32(90, 90, 90, 255));
  const float s = size * 0.5f / range;
  for (const cv::Point2f& e : r.residuals) {
    const ImVec2 p(std::clamp(c.x + e.x * s, p0.x, p0.x + size),
                   std::clamp(c.y + e.y * s, p0.y, p0.y + size));
    dl->AddRectFilled(p, ImVec2(p.x + 1.5f, p.y + 1.5f), IM_COL32(120, 200, 255, 200));
  }
  ImGui::Dummy(ImVec2(size, size));
}

}  // namespace

void draw_calibrate_panel(App& app) {
  const CalibrationJob::Snapshot& job = app.calibration();
  const bool running = job.state == CalibrationJob::State::kRunning;
  const bool can = !running && !app.status().session.empty();
  if (!can) ImGui::BeginDisabled();
  if (ImGui::Button("Calibrate session", ImVec2(200, 30))) app.calibrate();
  if (!can) ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::Text("%s  %.1f s", to_string(job.state), job.elapsed_s);
  if (!app.coverage().ready) {
    ImGui::SameLine();
    ImGui::TextColored(ImVec4(1, 0.6f, 0.2f, 1), "(coverage not ready)");
  }
  if (running) {
    const float frac =
        job.progress.total > 0 ? static_cast<float>(job.progress.done) / job.progress.total : 0.0f;
    const std::string overlay = job.progress.stage + " " + std::to_string(job.progress.done) + "/" +
                                std::to_string(job.progress.total);
    ImGui::ProgressBar(frac, ImVec2(-1, 0), overlay.c_str());
  }
  if (!job.log.empty() && ImGui::CollapsingHeader("pipeline log")) {
    ImGui::BeginChild("log", ImVec2(0, 100), true);
    for (const std::string& line : job.log) ImGui::TextUnformatted(line.c_str());
    if (running) ImGui::SetScrollHereY(1.0f);
    ImGui::EndChild();
  }
  if (job.state == CalibrationJob::State::kFailed) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextColored(ImVec4(1, 0.35f, 0.35f, 1), "%s", job.error.c_str());
    ImGui::PopTextWrapPos();
  }
  if (!job.result) return;

  const PipelineResult& res = *job.result;
  const CalibrationResult& cal = res.calibration;
  ImGui::Separator();
  ImGui::TextColored(res.quality_ok ? ImVec4(0.3f, 1, 0.3f, 1) : ImVec4(1, 0.4f, 0.3f, 1), "quality %s %s",
                     res.quality_ok ? "passed" : "FAILED:", res.quality_reason.c_str());
  ImGui::Text("n = %.4f +- %.4f%s   d = %.3f +- %.3f mm%s", cal.refractive_index.value,
              cal.refractive_index.sigma, cal.refractive_index.estimated ? "" : " (fixed)",
              cal.thickness_mm.value, cal.thickness_mm.sigma, cal.thickness_mm.estimated ? "" : " (fixed)");
  ImGui::Text("all residuals: rms %.3f px, mean %.3f, sd %.3f px over %d (outliers %d)", cal.residuals.rms_px,
              cal.residuals.mean_px, cal.residuals.std_px, cal.residuals.count, cal.residuals.outliers);
  if (ImGui::BeginTable("cams", 6, ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg)) {
    for (const char* h : {"camera", "side", "rms px", "mean +- sd px", "count", "Zhang rms"})
      ImGui::TableSetupColumn(h);
    ImGui::TableHeadersRow();
    for (const CameraCalibration& c : cal.cameras) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(c.name.c_str());
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(to_string(c.side));
      ImGui::TableNextColumn();
      ImGui::Text("%.3f", c.residuals.rms_px);
      ImGui::TableNextColumn();
      ImGui::Text("%.3f +- %.3f", c.residuals.mean_px, c.residuals.std_px);
      ImGui::TableNextColumn();
      ImGui::Text("%d", c.residuals.count);
      ImGui::TableNextColumn();
      ImGui::Text("%.3f", c.intrinsic_rms_px);
    }
    ImGui::EndTable();
  }

  const auto& residuals = app.residuals();
  if (residuals) {
    float range = 0.5f;
    for (const CameraResiduals& r : residuals->cameras) range = std::max(range, static_cast<float>(r.max_px));
    range = std::ceil(range * 2.0f) / 2.0f;
    ImGui::Text(
        "residuals at the solution over %d set(s), outliers apart; histogram of |r| in [0, %.1f] px, "
        "scatter +-%.1f px",
        residuals->sets_used, range, range);
    for (const CameraResiduals& r : residuals->cameras) {
      ImGui::PushID(r.camera.c_str());
      const std::vector<float> hist = residual_histogram(r.residuals, 24, range);
      char rms[32];
      std::snprintf(rms, sizeof rms, "%.3f", r.rms_px);  // rounded as in the table above
      const std::string overlay = r.camera + " rms " + rms + " px" +
                                  (r.outliers > 0 ? ", " + std::to_string(r.outliers) + " outliers" : "");
      ImGui::BeginGroup();
      ImGui::PlotHistogram("##hist", hist.data(), static_cast<int>(hist.size()), 0, overlay.c_str(), 0.0f,
                           FLT_MAX, ImVec2(ImGui::GetContentRegionAvail().x - 110.0f, 96));
      ImGui::EndGroup();
      ImGui::SameLine();
      draw_scatter(r, 96, range);
      ImGui::PopID();
    }
  }
  ImGui::Separator();
  path_row("calibration", res.calibration_path);
  if (!res.report_path.empty()) path_row("report", res.report_path);
  for (const std::string& p : res.export_paths) path_row("export", p);
  for (const std::string& w : res.warnings)
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "warning: %s", w.c_str());
}

}  // namespace rigcal::app
