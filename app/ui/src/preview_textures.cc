#include "preview_textures.h"

#include <GL/gl.h>

#include <opencv2/imgproc.hpp>

namespace rigcal::app {

PreviewTextures::~PreviewTextures() { clear(); }

void PreviewTextures::upload(const std::string& key, const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U) return;
  cv::Mat rgba;
  switch (image.channels()) {
    case 1:
      cv::cvtColor(image, rgba, cv::COLOR_GRAY2RGBA);
      break;
    case 3:
      cv::cvtColor(image, rgba, cv::COLOR_BGR2RGBA);
      break;
    case 4:
      cv::cvtColor(image, rgba, cv::COLOR_BGRA2RGBA);
      break;
    default:
      return;
  }
  Texture& tex = textures_[key];
  if (tex.id == 0) {
    GLuint id = 0;
    glGenTextures(1, &id);
    tex.id = id;
    glBindTexture(GL_TEXTURE_2D, id);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }
  glBindTexture(GL_TEXTURE_2D, tex.id);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  if (!rgba.isContinuous()) rgba = rgba.clone();
  if (tex.width != rgba.cols || tex.height != rgba.rows) {
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, rgba.cols, rgba.rows, 0, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
    tex.width = rgba.cols;
    tex.height = rgba.rows;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, rgba.cols, rgba.rows, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
  }
}

const Texture* PreviewTextures::find(const std::string& key) const {
  const auto it = textures_.find(key);
  return it == textures_.end() || it->second.id == 0 ? nullptr : &it->second;
}

void PreviewTextures::erase(const std::string& key) {
  const auto it = textures_.find(key);
  if (it == textures_.end()) return;
  GLuint id = it->second.id;
  if (id != 0) glDeleteTextures(1, &id);
  textures_.erase(it);
}

void PreviewTextures::clear() {
  for (auto& [key, tex] : textures_) {
    GLuint id = tex.id;
    if (id != 0) glDeleteTextures(1, &id);
  }
  textures_.clear();
}

}  // namespace rigcal::app
