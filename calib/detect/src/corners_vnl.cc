#include "rigcal/calib/detect/corners_vnl.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"

namespace rigcal {
namespace {

struct Row {
  int line;
  std::string filename, x, y, level;
};

std::vector<std::string> split_ws(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

double number(const std::string& s, const std::string& source, int line, const char* field) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size()) return v;
  } catch (const std::exception&) {
  }
  throw FormatError(source, line, field, std::string(field) + " must be a number or '-', got '" + s + "'");
}

// Five decimals as mrgingham writes them, or as many digits as it takes for the float to read back
// exactly (below 128 px five decimals can fall between two floats): a file rigcal writes gives
// rigcal-run --corners the very corners it detected.
std::string coordinate_text(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5f", static_cast<double>(v));
  if (static_cast<float>(std::strtod(buf, nullptr)) != v)
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  return buf;
}

}  // namespace

std::string corners_vnl_to_string(const std::vector<VnlEntry>& entries, int cols, int rows) {
  const size_t n = static_cast<size_t>(cols) * static_cast<size_t>(rows);
  std::string out = "# filename x y level\n";
  for (const auto& e : entries) {
    if (e.filename.empty() || e.filename.find_first_of(" \t\n\r") != std::string::npos)
      throw std::invalid_argument("corners.vnl cannot hold the file name '" + e.filename +
                                  "' (empty or containing white space)");
    if (e.corners.empty()) {
      out += e.filename + " - - -\n";
      continue;
    }
    if (e.corners.size() != n || (!e.levels.empty() && e.levels.size() != n))
      throw std::invalid_argument(e.filename + ": " + std::to_string(e.corners.size()) +
                                  " corners, the board has " + std::to_string(n));
    for (size_t k = 0; k < n; ++k) {
      const int level = e.levels.empty() ? 0 : e.levels[k];
      if (level < 0) {
        out += e.filename + " - - -\n";
        continue;
      }
      out += e.filename + " " + coordinate_text(e.corners[k].x) + " " + coordinate_text(e.corners[k].y) +
             " " + std::to_string(level) + "\n";
    }
  }
  return out;
}

void write_corners_vnl(const std::string& path, const std::vector<VnlEntry>& entries, int cols, int rows) {
  write_file_atomically(path, corners_vnl_to_string(entries, cols, rows));
}

std::vector<VnlEntry> parse_corners_vnl(const std::string& text, const std::string& source, int cols,
                                        int rows) {
  const size_t n = static_cast<size_t>(cols) * static_cast<size_t>(rows);
  std::vector<Row> data;
  bool have_level = true, seen_legend = false;
  std::istringstream in(text);
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    std::vector<std::string> w = split_ws(line);
    if (w.empty()) continue;
    if (w[0].rfind("##", 0) == 0 || w[0].rfind("#!", 0) == 0)
      continue;  // vnlog comments (mrgingham's first line)
    if (w[0][0] == '#') {
      // The first other comment is vnlog's legend naming the columns; later ones are comments.
      if (seen_legend || !data.empty()) continue;
      seen_legend = true;
      if (w[0] == "#")
        w.erase(w.begin());
      else
        w[0] = w[0].substr(1);
      const bool with = w == std::vector<std::string>{"filename", "x", "y", "level"};
      const bool without = w == std::vector<std::string>{"filename", "x", "y"};
      if (!with && !without)
        throw FormatError(source, line_no, "legend",
                          "expected the legend '# filename x y level', got '" + line + "'");
      have_level = with;
      continue;
    }
    if (!seen_legend)
      throw FormatError(source, line_no, "legend", "missing the legend '# filename x y level'");
    const size_t want = have_level ? 4 : 3;
    // mrgingham writes an image without a detection as "filename - -" under a legend with level.
    if (w.size() == 3 && have_level && w[1] == "-" && w[2] == "-") w.push_back("-");
    if (w.size() != want)
      throw FormatError(source, line_no, "",
                        "expected " + std::to_string(want) + " fields, got " + std::to_string(w.size()));
    data.push_back({line_no, w[0], w[1], w[2], have_level ? w[3] : "0"});
  }

  std::vector<VnlEntry> entries;
  for (size_t start = 0; start < data.size();) {
    size_t end = start;
    while (end < data.size() && data[end].filename == data[start].filename) ++end;
    const size_t count = end - start;
    VnlEntry e;
    e.filename = data[start].filename;
    e.line = data[start].line;
    if (count == 1 && data[start].x == "-") {
      entries.push_back(std::move(e));
      start = end;
      continue;
    }
    if (count != n)
      throw FormatError(source, data[start].line, e.filename,
                        e.filename + " has " + std::to_string(count) + " rows, a " + std::to_string(cols) +
                            "x" + std::to_string(rows) + " board needs " + std::to_string(n) +
                            " (or one '- - -' row)");
    for (size_t k = start; k < end; ++k) {
      const Row& r = data[k];
      if (r.x == "-" || r.y == "-" || r.level == "-") {
        e.corners.emplace_back(0.f, 0.f);
        e.levels.push_back(-1);
        continue;
      }
      e.corners.emplace_back(static_cast<float>(number(r.x, source, r.line, "x")),
                             static_cast<float>(number(r.y, source, r.line, "y")));
      const double level = number(r.level, source, r.line, "level");
      e.levels.push_back(level < 0 ? -1 : static_cast<int>(level));
    }
    entries.push_back(std::move(e));
    start = end;
  }
  return entries;
}

std::vector<VnlEntry> load_corners_vnl(const std::string& path, int cols, int rows) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::system_error& e) {
    throw FormatError(path, 0, "", std::string("cannot read: ") + e.code().message());
  }
  return parse_corners_vnl(text, path, cols, rows);
}

}  // namespace rigcal
