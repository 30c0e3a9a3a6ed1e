#pragma once
// The report's scripts, compiled into the library from their files (calib/pipeline/CMakeLists.txt,
// cmake/embed_text.cmake): index.html carries them inline, so it opens offline on its own.

namespace rigcal {

// Chart.js (/usr/share/javascript/chart.js/chart.min.js of Debian's libjs-chart.js, MIT).
extern const char kChartJs[];
// Ours: calib/pipeline/report/report.js, which draws the plots from the page's JSON data.
extern const char kReportJs[];

}  // namespace rigcal
