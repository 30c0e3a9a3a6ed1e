#pragma once
// --screenshot: the rendered frame read back from OpenGL and written as a PNG, plus a small JSON
// beside it with where each camera tile's image was drawn (what the GUI test inspects).

#include <map>
#include <string>

#include "app.h"

namespace rigcal::app {

// Reads the current framebuffer (call after rendering, before swapping). Writes atomically;
// false with *error set when reading or writing fails.
bool save_screenshot(const std::string& path, int width, int height, std::string* error);

// PATH.json: {"width":W,"height":H,"tiles":{"cam1":[x0,y0,x1,y1],...}} in framebuffer pixels.
bool save_layout(const std::string& path, int width, int height, float scale,
                 const std::map<std::string, UiRect>& tiles, std::string* error);

}  // namespace rigcal::app
