#pragma once
// The data a report page (report/index.html, calib/pipeline/src/report_data.h) carries for its
// plots, read back as a browser reads it: the text of <script type="application/json"
// id="rigcal-data">, parsed.

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace rigcal::test {

inline nlohmann::json report_page_data(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"rigcal-data\">";
  const std::size_t begin = html.find(open);
  if (begin == std::string::npos) throw std::runtime_error("the page holds no rigcal-data");
  const std::size_t end = html.find("</script>", begin);
  if (end == std::string::npos) throw std::runtime_error("rigcal-data is not closed");
  return nlohmann::json::parse(html.substr(begin + open.size(), end - begin - open.size()));
}

}  // namespace rigcal::test
