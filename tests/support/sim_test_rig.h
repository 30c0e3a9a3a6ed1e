#pragma once
// Small rigs for the simulator tests: the paper's board (14 x 13 corners, 12 mm, 4 mm glass,
// n = 1.5) seen by 640x512 cameras (the paper's 2592x2048 camera scaled by 1/4.05), so that a
// frame renders in milliseconds.

#include <string>
#include <vector>

#include "rigcal/calib/formats/rig_config.h"

namespace rigcal::test {

inline RigConfig sim_test_rig(const std::vector<Side>& sides, int width = 640, int height = 512) {
  RigConfig rig;
  rig.name = "sim-test";
  for (std::size_t k = 0; k < sides.size(); ++k) {
    CameraConfig cam;
    cam.name = "cam" + std::to_string(k + 1);
    cam.device = "sim-" + cam.name;
    cam.backend = Backend::kFake;
    cam.side = sides[k];
    cam.width = width;
    cam.height = height;
    rig.cameras.push_back(cam);
  }
  rig.master = rig.cameras.front().name;
  rig.board.cols = 14;
  rig.board.rows = 13;
  rig.board.square_mm = 12;
  rig.board.glass.thickness_mm = 4;
  rig.board.glass.refractive_index = 1.5;
  return rig;
}

}  // namespace rigcal::test
