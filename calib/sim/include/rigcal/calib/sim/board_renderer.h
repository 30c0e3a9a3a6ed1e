#pragma once
// Renders one camera's image of the glass board by inverse ray tracing (docs/simulator.md,
// "Physics"): each pixel's ray is undistorted (camera_model.h), taken into the board frame, for a
// camera beyond the glass refracted at the face z = d by exact Snell (snell.h, the paper's eq. 8)
// and carried on to the print z = 0; the print is shaded with the checker of board_detector.h
// (square (a, b) black when a + b is even), a white margin round it and background beyond.
// Anti-aliasing integrates over the pixel footprint: a pixel whose four corners fall in one cell
// of the print is uniform; for the others the footprint (the quadrilateral of the traced corners)
// is cut along the cell boundaries it crosses and the pieces' radiances are averaged by area, so
// edges are placed exactly whatever their angle to the pixel grid. Then optics
// blur (Gaussian, and optionally linear motion blur), optional specular reflections, clutter in the
// background and vignetting, sensor noise (read + shot) and quantisation to 8 bits (or 10-16 bits
// in 16-bit words, as Mono12 cameras deliver); optionally an RGGB Bayer mosaic.
//
// Whether a camera sees the print directly or through the glass follows from where its centre
// lies (z < 0 or z > d), not from its side in the rig file: an intrinsic set turns the print
// towards a back camera.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "rigcal/calib/geometry/camera_model.h"
#include "rigcal/calib/geometry/pose.h"
#include "rigcal/calib/sim/rig_generator.h"

namespace rigcal {

struct BoardAppearance {
  int cols = 0;  // inner corners
  int rows = 0;
  double square_mm = 0;
  double margin_mm = 0;  // white margin round the (cols+1) x (rows+1) squares
  double thickness_mm = 0;
  double refractive_index = 1.5;
  // A glass wedge: the far face tilted by this angle about the board's y axis through the
  // pattern's centre, so the glass is thickness_mm thick there and thicker towards +x. 0: the
  // parallel slab the calibration models; a few hundredths of a degree: a model error to test
  // validation with (docs/simulator.md).
  double wedge_deg = 0;
  double black_dn = 30;   // radiance of the print's black, white and of the background, in
  double white_dn = 215;  // 8-bit digital numbers before vignetting and noise
  double background_dn = 90;
  double glass_transmittance = 0.92;  // seen through the glass (two Fresnel losses of ~4 %)
};

// The print, glass and margin of a simulated rig's board, with the default radiances.
BoardAppearance board_appearance(const SimRig& rig);

struct SensorOptions {
  double blur_sigma_px = 0.7;    // optics; 0: none
  double read_noise_dn = 1.0;    // Gaussian read noise; 0 disables all noise (shot too)
  double electrons_per_dn = 40;  // shot noise variance = signal / electrons_per_dn; 0: none
  double vignetting = 0;         // relative fall-off at the image corner (cos^4-like, quadratic in r)
  int reflections = 0;           // specular blobs to add on the board (the paper's outliers)
  bool bayer = false;            // RGGB mosaic of a grey scene seen through R, G, B filters
  // Linear motion blur of this length in px along motion_blur_deg (image x towards y); 0: none.
  double motion_blur_px = 0;
  double motion_blur_deg = 0;
  // Bright lines (cables, truss edges) and blobs (lamps) in the background round the board: a studio
  // rather than a clean backdrop. Drawn only where the print is not seen.
  int clutter = 0;
  // 8: CV_8UC1. 10..16: CV_16UC1 with white at 2^bits - 1 times the 8-bit radiance scale (the read
  // noise stays in 8-bit DN), as a Mono12 camera's 16-bit words.
  int bit_depth = 8;
};

// The undistorted ray of every pixel corner of one camera, computed once and shared by all its
// frames (the inverse distortion is the costly part of a ray). Grid point (i, j), i in [0, w],
// j in [0, h], is the pixel position (i - 0.5, j - 0.5).
class PixelRays {
 public:
  // Throws std::invalid_argument when the distortion cannot be inverted somewhere on the image.
  explicit PixelRays(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& intrinsics() const { return intr_; }
  int width() const { return intr_.width; }
  int height() const { return intr_.height; }
  // Normalised image point (X/Z, Y/Z) of grid point (i, j).
  Eigen::Vector2d at(int i, int j) const {
    const std::size_t k = 2 * (static_cast<std::size_t>(j) * (intr_.width + 1) + i);
    const double yd = (j - 0.5 - intr_.p[kCy]) / intr_.p[kFy];
    const double xd = (i - 0.5 - intr_.p[kCx] - intr_.p[kSkew] * yd) / intr_.p[kFx];
    return {xd + delta_[k], yd + delta_[k + 1]};
  }

 private:
  CameraIntrinsics intr_;
  // Undistorted minus distorted normalised point, as float: the correction is small, so float
  // keeps it to ~1e-9, i.e. 1e-5 px.
  std::vector<float> delta_;
};

// Where the ray of normalised image point xn meets the print, in board coordinates, for a camera
// with the given board-to-camera pose; false when it misses (points away, total reflection).
// Throws std::invalid_argument when the camera centre lies inside the glass (0 <= z <= d).
bool trace_to_print(const Pose& camera_from_board, double thickness_mm, double refractive_index,
                    const Eigen::Vector2d& xn, Eigen::Vector2d* board_xy);

// Renders the frame, CV_8UC1 (Mono8, or raw BayerRG8 when options.bayer; CV_16UC1 for a bit depth
// above 8). Throws std::invalid_argument for a bit depth outside 8..16. Noise, reflections and
// clutter come from `seed` only: the same seed gives the same bytes with any number of threads. Runs in
// the caller's TBB arena.
cv::Mat render_board(const PixelRays& rays, const Pose& camera_from_board, const BoardAppearance& board,
                     const SensorOptions& options, std::uint64_t seed);

}  // namespace rigcal
