#pragma once
// Writing YAML, the one way rigcal does: yaml-cpp's emitter, numbers as the shortest text that reads
// back bit-exact, strings quoted where a reader would take them for something else. The rig file,
// session.yaml, calibration.yaml and the exports (OpenCV, Kalibr) are all written through these.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>

namespace rigcal::yaml_io {

std::string format_double(double v);  // shortest text that reads back bit-exact; .nan/.inf/-.inf
void emit_double(YAML::Emitter& out, double v);
void emit_doubles_flow(YAML::Emitter& out, const double* v, std::size_t n);
// Quoted when a YAML reader would otherwise see a number, a boolean or null.
void emit_string(YAML::Emitter& out, const std::string& s);
void emit_key(YAML::Emitter& out, const char* key);
std::string finish(const YAML::Emitter& out);  // the text, ending in a newline

}  // namespace rigcal::yaml_io
