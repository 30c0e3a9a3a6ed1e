#pragma once
// OpenGL textures holding the latest preview image of each camera (UI thread only: needs the
// GL context).

#include <map>
#include <string>

#include <opencv2/core.hpp>

namespace rigcal::app {

struct Texture {
  unsigned int id = 0;  // GL name; 0 when nothing uploaded yet
  int width = 0;
  int height = 0;
};

class PreviewTextures {
 public:
  PreviewTextures() = default;
  ~PreviewTextures();
  PreviewTextures(const PreviewTextures&) = delete;
  PreviewTextures& operator=(const PreviewTextures&) = delete;

  // 8-bit grey, BGR or BGRA; reallocates only when the size changes.
  void upload(const std::string& key, const cv::Mat& image);
  const Texture* find(const std::string& key) const;
  void erase(const std::string& key);
  void clear();

 private:
  std::map<std::string, Texture> textures_;
};

// ImGui takes a texture as an opaque pointer-sized id.
inline void* imgui_id(const Texture& texture) {
  return reinterpret_cast<void*>(static_cast<std::uintptr_t>(texture.id));
}

}  // namespace rigcal::app
