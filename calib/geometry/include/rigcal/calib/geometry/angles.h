#pragma once
// Rig files, reports and the simulator's options give angles in degrees; the geometry takes radians.

namespace rigcal {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;  // one degree in radians

}  // namespace rigcal
