#include "rigcal/acquire/status_text.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace rigcal {

using nlohmann::json;

namespace {

// Columns padded to their widest cell, two spaces apart, numbers right-aligned under their
// header; the last column is not padded (a long last error does not push the others apart).
class TextTable {
 public:
  enum class Align { kLeft, kRight };
  struct Column {
    std::string header;
    Align align = Align::kLeft;
  };

  explicit TextTable(std::vector<Column> columns) : columns_(std::move(columns)) {}
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }

  void print(const std::string& indent, std::ostringstream& os) const {
    std::vector<std::size_t> width(columns_.size());
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      width[c] = columns_[c].header.size();
      for (const auto& row : rows_) width[c] = std::max(width[c], row[c].size());
    }
    std::vector<std::string> header;
    for (const Column& column : columns_) header.push_back(column.header);
    print_row(header, width, indent, os);
    for (const auto& row : rows_) print_row(row, width, indent, os);
  }

 private:
  void print_row(const std::vector<std::string>& row, const std::vector<std::size_t>& width,
                 const std::string& indent, std::ostringstream& os) const {
    std::string line = indent;
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      const bool last = c + 1 == columns_.size();
      if (c > 0) line += "  ";
      if (columns_[c].align == Align::kRight) {
        line += pad + row[c];
      } else {
        line += row[c] + (last ? "" : pad);
      }
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    os << line << "\n";
  }

  std::vector<Column> columns_;
  std::vector<std::vector<std::string>> rows_;
};

std::string fixed(double v, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

// 8000 as "8000", 8000.5 as "8000.5".
std::string plain(double v) { return fixed(v, v == std::floor(v) ? 0 : 1); }

// "1 frame" / "3 frames".
std::string count(std::uint64_t n, const std::string& one, const std::string& many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

// What a camera lost since the daemon started, "" when nothing: the figures an operator acts on
// (a cable, the GigE settings of docs/acquisition.md); resyncs are frames that were recovered.
// A disconnected camera's current disconnect is its own problem, not counted here.
std::string losses(const protocol::CameraStatus& camera) {
  const protocol::Counters& c = camera.counters;
  std::vector<std::string> parts;
  if (c.missing) parts.push_back(count(c.missing, "frame missing", "frames missing"));
  if (c.failed) parts.push_back(count(c.failed, "frame incomplete", "frames incomplete"));
  if (c.missing_packets)
    parts.push_back(count(c.missing_packets, "GigE packet missing", "GigE packets missing"));
  if (c.underruns) parts.push_back(count(c.underruns, "buffer underrun", "buffer underruns"));
  if (c.overflows)
    parts.push_back(
        count(c.overflows, "frame dropped from a full queue", "frames dropped from a full queue"));
  const std::uint64_t earlier = camera.connected || c.disconnects == 0 ? c.disconnects : c.disconnects - 1;
  if (earlier) parts.push_back(count(earlier, "earlier disconnect", "earlier disconnects"));
  std::string out;
  for (std::size_t k = 0; k < parts.size(); ++k) out += (k ? ", " : "") + parts[k];
  return out;
}

// The rows in the order an operator reads them: disconnected cameras, then those that lost
// frames, then the rest, each group in the rig's order.
template <typename Camera, typename Rank>
std::vector<const Camera*> problems_first(const std::vector<Camera>& cameras, Rank rank) {
  std::vector<const Camera*> out;
  for (const Camera& c : cameras) out.push_back(&c);
  std::stable_sort(out.begin(), out.end(),
                   [&](const Camera* a, const Camera* b) { return rank(*a) < rank(*b); });
  return out;
}

int camera_rank(const protocol::CameraStatus& c) {
  if (!c.connected) return 0;
  return losses(c).empty() ? 2 : 1;
}

// A figure with 3 significant digits, "-" for none.
std::string figure(std::optional<double> v) {
  if (!v) return "-";
  std::ostringstream os;
  os.precision(3);
  os << *v;
  return os.str();
}

// "0.031 / 0.02" (against its target) or "0.031".
std::string against(std::optional<double> value, std::optional<double> target) {
  std::string out = figure(value);
  if (target) out += " / " + figure(target);
  return out;
}

std::string predicted_text(const protocol::PredictedFigures& p) {
  const protocol::SigmaFigures& f = p.sigma;
  std::string out =
      "position " + figure(f.position_mm) + " mm, orientation " + figure(f.orientation_deg) + " deg";
  if (f.index) out += ", n " + figure(f.index);
  out += ", focal " + figure(f.focal_px) + " px, principal " + figure(f.principal_px) + " px" +
         (p.enough ? " (enough)" : "");
  return out;
}

void sigma_table(const protocol::Guidance& g, std::ostringstream& os) {
  const protocol::SigmaFigures& t = g.targets;
  char line[256];
  std::snprintf(line, sizeof line, "  %-14s %-18s %-18s %-16s %s\n", "1 sigma", "position mm",
                "orientation deg", "focal px", "principal px");
  os << line;
  for (const protocol::GuidanceCamera& c : g.cameras) {
    const std::string name = c.name + (c.master ? " (master)" : "");
    const std::string pos = c.master ? "-" : against(c.position_mm, t.position_mm);
    const std::string ori = c.master ? "-" : against(c.orientation_deg, t.orientation_deg);
    std::snprintf(line, sizeof line, "  %-14s %-18s %-18s %-16s %-16s %s\n", name.c_str(), pos.c_str(),
                  ori.c_str(), against(c.focal_px, t.focal_px).c_str(),
                  against(c.principal_px, t.principal_px).c_str(), c.met ? "met" : "NOT MET");
    os << line;
  }
}

void guidance_text(const protocol::Guidance& g, std::ostringstream& os) {
  const bool figures = g.state == "solved" || g.state == "solving";
  const bool rejected = g.state == "rejected";
  os << "guidance: " << g.state << ", " << g.global_sets << " global and " << g.intrinsic_sets
     << " intrinsic sets";
  if (figures || rejected)
    os << ", rms " << figure(g.rms_px) << " px, update " << figure(g.solve_ms) << " ms";
  os << "\n";
  if (rejected) {
    // The rejected solution's sigma describe nothing: the reason and the sets to look at only.
    os << "  " << protocol::rejection_text(g) << "\n";
    return;
  }
  if (!g.message.empty()) os << "  " << g.message << "\n";
  if (!g.suspect_sets.empty()) {
    os << "  taken out as inconsistent: set" << (g.suspect_sets.size() > 1 ? "s" : "");
    for (std::size_t k = 0; k < g.suspect_sets.size(); ++k) os << (k ? ", " : " ") << g.suspect_sets[k];
    os << "\n";
  }
  if (figures && !g.cameras.empty()) sigma_table(g, os);
  const auto parameter = [&](const char* label, const std::optional<protocol::GuidanceParameter>& p) {
    if (!p) return;
    os << "  " << label << " " << figure(p->value) << ", 1 sigma " << against(p->sigma, p->target)
       << (p->met ? " met" : " NOT MET") << "\n";
  };
  parameter("n", g.index);
  parameter("d mm", g.thickness_mm);
  if (!g.has_targets) {
    os << "  no targets in the rig file (quality.target_sigma_*)\n";
  } else if (g.enough) {
    os << "  ENOUGH: every target is met\n";
  } else {
    os << "  not enough yet; limiting: " << g.limiting << "\n";
  }
  if (g.suggestion) os << "  next global set, predicted: " << predicted_text(g.suggestion->predicted) << "\n";
  for (const protocol::Suggestion& s : g.intrinsic_suggestions) {
    os << "  next intrinsic set of " << s.camera.value_or("?")
       << ", predicted: " << predicted_text(s.predicted) << "\n";
  }
}

void auto_capture_text(const protocol::AutoCaptureState& a, std::ostringstream& os) {
  os << "auto-capture: ";
  if (!a.enabled) {
    os << "off\n";
    return;
  }
  os << "on for "
     << (a.kind == "intrinsic" && a.camera ? "intrinsic sets of " + *a.camera : std::string("global sets"))
     << ", " << (a.state.empty() ? std::string("?") : a.state);
  if (!a.message.empty()) os << ": " << a.message;
  os << "\n";
}

}  // namespace

std::string status_to_text(const protocol::Status& s) {
  std::ostringstream os;
  const auto connected = static_cast<std::size_t>(std::count_if(
      s.cameras.begin(), s.cameras.end(), [](const protocol::CameraStatus& c) { return c.connected; }));
  os << "rigcal-acquire: rig " << s.rig << ", " << s.trigger_mode << " trigger, " << connected << " of "
     << s.cameras.size() << " cameras connected, " << (s.capturing ? "capturing" : "idle") << "; session "
     << s.session << "\n";

  std::vector<std::string> problems;
  const std::vector<const protocol::CameraStatus*> rows = problems_first(s.cameras, camera_rank);
  for (const protocol::CameraStatus* c : rows) {
    if (!c->connected) {
      problems.push_back(c->name + " disconnected: " + (c->last_error.empty() ? "no answer" : c->last_error) +
                         " (capture_global is refused until it is back)");
    }
    const std::string lost = losses(*c);
    if (!lost.empty()) problems.push_back(c->name + " since the daemon started: " + lost);
  }
  if (s.guidance.state == "rejected") problems.push_back("guidance " + protocol::rejection_text(s.guidance));
  if (s.guidance.state == "failed") {
    problems.push_back("guidance failed" + (s.guidance.message.empty() ? "" : ": " + s.guidance.message));
  }
  if (problems.empty()) {
    os << "problems: none\n";
  } else {
    os << "problems:\n";
    for (const std::string& p : problems) os << "  " << p << "\n";
  }

  using Align = TextTable::Align;
  TextTable table({{"camera"},
                   {"side"},
                   {"connected"},
                   {"fps", Align::kRight},
                   {"exposure us", Align::kRight},
                   {"gain dB", Align::kRight},
                   {"frames", Align::kRight},
                   {"missing", Align::kRight},
                   {"incomplete", Align::kRight},
                   {"last error"}});
  for (const protocol::CameraStatus* c : rows) {
    table.add({c->name, c->side, c->connected ? "yes" : "no", fixed(c->fps, 1), plain(c->exposure_us),
               fixed(c->gain_db, 1), std::to_string(c->counters.completed),
               std::to_string(c->counters.missing), std::to_string(c->counters.failed),
               c->last_error.empty() ? "-" : c->last_error});
  }
  os << "cameras:\n";
  table.print("  ", os);

  os << "sets: " << s.sets << " in the session, the next is set " << s.next_set_id << "; board "
     << s.board.cols << "x" << s.board.rows << " inner corners, " << plain(s.board.square_mm)
     << " mm squares\n";
  guidance_text(s.guidance, os);
  auto_capture_text(s.auto_capture, os);
  return os.str();
}

std::string cameras_to_text(const protocol::Cameras& m) {
  std::ostringstream os;
  const std::vector<const protocol::CameraInfo*> rows =
      problems_first(m.cameras, [](const protocol::CameraInfo& c) { return c.connected ? 1 : 0; });
  const auto connected = static_cast<std::size_t>(std::count_if(
      m.cameras.begin(), m.cameras.end(), [](const protocol::CameraInfo& c) { return c.connected; }));
  os << connected << " of " << m.cameras.size() << " cameras connected\n";
  std::vector<std::string> problems;
  for (const protocol::CameraInfo* c : rows) {
    if (!c->connected) problems.push_back(c->name + " disconnected (rigcal-ctl status says why)");
  }
  if (problems.empty()) {
    os << "problems: none\n";
  } else {
    os << "problems:\n";
    for (const std::string& p : problems) os << "  " << p << "\n";
  }
  TextTable table({{"camera"},
                   {"side"},
                   {"connected"},
                   {"backend"},
                   {"serial"},
                   {"image"},
                   {"pixel format"},
                   {"device"}});
  for (const protocol::CameraInfo* c : rows) {
    table.add({c->name + (c->master ? " (master)" : ""), c->side, c->connected ? "yes" : "no", c->backend,
               c->serial.empty() ? "-" : c->serial,
               std::to_string(c->width) + "x" + std::to_string(c->height), c->pixel_format, c->device});
  }
  os << "cameras:\n";
  table.print("  ", os);
  return os.str();
}

std::string guidance_to_text(const json& g, const json& a) {
  std::ostringstream os;
  if (g.is_object()) {
    try {
      guidance_text(protocol::read_guidance(g, "guidance"), os);
    } catch (const std::invalid_argument& e) {
      os << "guidance: " << e.what() << "\n";
    }
  }
  if (a.is_object()) {
    try {
      auto_capture_text(protocol::read_auto_capture_state(a, "auto_capture"), os);
    } catch (const std::invalid_argument& e) {
      os << "auto-capture: " << e.what() << "\n";
    }
  }
  return os.str();
}

}  // namespace rigcal
