#pragma once
// Exports of a calibration for other tools. None of them can carry the glass: they describe the
// cameras (intrinsics and relative poses), which is all a user of the rig needs once the board is
// gone. docs/exports.md says what each keeps and drops.

#include <string>
#include <vector>

#include "rigcal/calib/formats/calibration_file.h"

namespace rigcal {

// OpenCV FileStorage YAML of one camera: image_width, image_height, camera_matrix,
// distortion_coefficients (k1 k2 p1 p2 k3), and R, T mapping master coordinates into the camera's.
std::string opencv_camera_yaml(const CameraCalibration& camera, const std::string& master);

// OpenCV FileStorage YAML of a stereo pair in stereoCalibrate's convention: M1, D1, M2, D2, and
// R, T with X_b = R X_a + T (millimetres).
std::string opencv_stereo_yaml(const CameraCalibration& a, const CameraCalibration& b);

// Kalibr camchain.yaml: pinhole-radtan cameras in rig order, T_cn_cnm1 (metres) chaining each
// camera to the previous one. Kalibr's radtan has no k3 and pinhole no skew: a non-zero value
// of either is reported in `dropped` and written as a comment.
std::string kalibr_camchain_yaml(const CalibrationResult& result, std::vector<std::string>* dropped);

// mrcal .cameramodel (LENSMODEL_OPENCV5, extrinsics rt_cam_ref with the master as reference,
// metres). Empty with *why_not set when mrcal cannot represent the camera (non-zero skew).
std::string mrcal_cameramodel(const CameraCalibration& camera, std::string* why_not);

// Writes every export under dir (opencv/, kalibr/, mrcal/), each atomically; returns the paths
// written and appends to warnings what could not be represented.
std::vector<std::string> write_exports(const CalibrationResult& result, const std::string& dir,
                                       std::vector<std::string>* warnings);

}  // namespace rigcal
