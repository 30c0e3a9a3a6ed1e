#include "screenshot.h"

#include <GL/gl.h>

#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "rigcal/calib/formats/atomic_file.h"

namespace rigcal::app {
namespace {

bool write_atomically(const std::string& path, std::string_view content, std::string* error) {
  try {
    write_file_atomically(path, content);
    return true;
  } catch (const std::system_error& e) {
    *error = e.what();
    return false;
  }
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
  std::vector<uchar> png;
  try {
    if (!cv::imencode(".png", bgr, png)) {
      *error = "cannot encode " + path + " as PNG";
      return false;
    }
  } catch (const cv::Exception& e) {
    *error = "cannot encode " + path + " as PNG: " + e.what();
    return false;
  }
  return write_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()),
                          error);
}

bool save_layout(const std::string& path, int width, int height, float scale,
                 const std::map<std::string, UiRect>& tiles, std::string* error) {
  nlohmann::json j = {{"width", width}, {"height", height}, {"tiles", nlohmann::json::object()}};
  for (const auto& [name, r] : tiles) {
    j["tiles"][name] = {r.min.x * scale, r.min.y * scale, r.max.x * scale, r.max.y * scale};
  }
  return write_atomically(path, j.dump(2) + "\n", error);
}

}  // namespace rigcal::app
