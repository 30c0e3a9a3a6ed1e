#include "screenshot.h"

#include <GL/gl.h>

#include <filesystem>
#include <fstream>
#include <system_error>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace rigcal::app {
namespace {

bool rename_into_place(const std::string& tmp, const std::string& path, std::string* error) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    *error = "cannot rename " + tmp + " to " + path + ": " + ec.message();
    std::filesystem::remove(tmp, ec);
    return false;
  }
  return true;
}

}  // namespace

bool save_screenshot(const std::string& path, int width, int height, std::string* error) {
  cv::Mat rgba(height, width, CV_8UC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  if (glGetError() != GL_NO_ERROR) {
    *error = "glReadPixels failed";
    return false;
  }
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::flip(bgr, bgr, 0);  // OpenGL rows start at the bottom
  const std::string tmp = path + ".tmp.png";
  try {
    if (!cv::imwrite(tmp, bgr)) {
      *error = "cannot write " + tmp;
      return false;
    }
  } catch (const cv::Exception& e) {
    *error = "cannot write " + tmp + ": " + e.what();
    return false;
  }
  return rename_into_place(tmp, path, error);
}

bool save_layout(const std::string& path, int width, int height, float scale,
                 const std::map<std::string, UiRect>& tiles, std::string* error) {
  nlohmann::json j = {{"width", width}, {"height", height}, {"tiles", nlohmann::json::object()}};
  for (const auto& [name, r] : tiles) {
    j["tiles"][name] = {r.min.x * scale, r.min.y * scale, r.max.x * scale, r.max.y * scale};
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) {
      *error = "cannot write " + tmp;
      return false;
    }
  }
  return rename_into_place(tmp, path, error);
}

}  // namespace rigcal::app
