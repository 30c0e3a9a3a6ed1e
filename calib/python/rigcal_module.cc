// The Python module `rigcal` (docs/measurement.md, "From Python"): a calibration.yaml as cameras
// that project and triangulate, numpy arrays in and out, over calib/measure.
//
//   import rigcal
//   cal = rigcal.Calibration.load("calibration.yaml")
//   uv = cal.project("cam2", points_mm)                      # N x 3 -> N x 2 (NaN: not in front)
//   X, C = cal.triangulate({"cam1": uv1, "cam2": uv2})       # N x 2 each (NaN rows: not seen)

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "rigcal/calib/formats/format_error.h"
#include "rigcal/calib/measure/measurement_rig.h"
#include "rigcal/calib/measure/rig_point_projection.h"
#include "rigcal/calib/measure/triangulation.h"

namespace py = pybind11;

namespace rigcal {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The loaded rig; the only state is the calibration itself.
class Calibration {
 public:
  static Calibration load(const std::string& path) { return Calibration(load_measurement_rig(path)); }

  std::vector<std::string> cameras() const {
    std::vector<std::string> names;
    for (const MeasurementCamera& c : rig_.cameras) names.push_back(c.name);
    return names;
  }

  // A camera by its name or its index in `cameras`.
  int camera(const py::object& which) const {
    if (py::isinstance<py::str>(which)) {
      const std::string name = which.cast<std::string>();
      const int k = rig_.camera_index(name);
      if (k < 0) throw py::key_error("camera '" + name + "' is not in the calibration");
      return k;
    }
    const int k = which.cast<int>();
    if (k < 0 || k >= static_cast<int>(rig_.cameras.size())) {
      throw py::index_error("camera index " + std::to_string(k) + " is out of range");
    }
    return k;
  }

  Array project(const py::object& which, const Array& points) const {
    const MeasurementCamera& c = rig_.cameras[static_cast<std::size_t>(camera(which))];
    if (points.ndim() != 2 || points.shape(1) != 3) throw py::value_error("points_mm must be an N x 3 array");
    const auto in = points.unchecked<2>();
    Array out({points.shape(0), py::ssize_t{2}});
    auto o = out.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < points.shape(0); ++i) {
      Eigen::Vector2d px;
      if (project_rig_point<double>(c.intrinsics.data(), c.camera_from_master.data(), Side::kFront, nullptr,
                                    1.0, 0.0, Eigen::Vector3d(in(i, 0), in(i, 1), in(i, 2)), &px)) {
        o(i, 0) = px.x();
        o(i, 1) = px.y();
      } else {
        o(i, 0) = o(i, 1) = std::numeric_limits<double>::quiet_NaN();
      }
    }
    return out;
  }

  py::tuple triangulate(const py::dict& observations, double pixel_sigma,
                        bool calibration_uncertainty) const {
    std::vector<std::pair<int, Array>> views;
    py::ssize_t n = -1;
    for (const auto& [key, value] : observations) {
      const Array uv = value.cast<Array>();
      if (uv.ndim() != 2 || uv.shape(1) != 2)
        throw py::value_error("each camera's pixels must be an N x 2 array");
      if (n >= 0 && uv.shape(0) != n)
        throw py::value_error("every camera must give the same number of points");
      n = uv.shape(0);
      views.emplace_back(camera(py::reinterpret_borrow<py::object>(key)), uv);
    }
    if (n < 0) throw py::value_error("no observations");
    TriangulationOptions options;
    options.pixel_sigma_px = pixel_sigma;
    options.calibration_uncertainty = calibration_uncertainty;
    Array points({n, py::ssize_t{3}});
    Array covariances({n, py::ssize_t{3}, py::ssize_t{3}});
    auto p = points.mutable_unchecked<2>();
    auto c = covariances.mutable_unchecked<3>();
    for (py::ssize_t i = 0; i < n; ++i) {
      std::vector<PointObservation> obs;
      for (const auto& [k, uv] : views) {
        const auto a = uv.unchecked<2>();
        if (std::isfinite(a(i, 0)) && std::isfinite(a(i, 1)))
          obs.push_back({k, Eigen::Vector2d(a(i, 0), a(i, 1))});
      }
      TriangulatedPoint t;
      try {
        t = triangulate_point(rig_, obs, options);
      } catch (const TriangulationError& e) {
        throw py::value_error("point " + std::to_string(i) + ": " + e.what());
      }
      const Eigen::Matrix3d C = t.covariance();
      for (int r = 0; r < 3; ++r) {
        p(i, r) = t.X_mm(r);
        for (int q = 0; q < 3; ++q) c(i, r, q) = C(r, q);
      }
    }
    return py::make_tuple(points, covariances);
  }

  const MeasurementRig& rig() const { return rig_; }

 private:
  explicit Calibration(MeasurementRig rig) : rig_(std::move(rig)) {}
  MeasurementRig rig_;
};

}  // namespace
}  // namespace rigcal

PYBIND11_MODULE(rigcal, m) {
  using rigcal::Calibration;
  m.doc() = "rigcal: measure with a calibrated camera rig (calibration.yaml of rigcal-run)";
  py::register_exception<rigcal::FormatError>(m, "FormatError", PyExc_ValueError);
  py::register_exception<rigcal::MeasurementError>(m, "MeasurementError", PyExc_ValueError);
  py::class_<Calibration>(m, "Calibration")
      .def_static("load", &Calibration::load, py::arg("path"),
                  "Reads a calibration.yaml; FormatError names the file, line and key of what it cannot read")
      .def_property_readonly("cameras", &Calibration::cameras,
                             "The cameras' names, the master first as in the file")
      .def_property_readonly("master",
                             [](const Calibration& c) { return c.rig().cameras[c.rig().master].name; })
      .def_property_readonly(
          "pixel_sigma", [](const Calibration& c) { return c.rig().pixel_sigma_px; },
          "The pixel noise per coordinate of the calibration's residuals")
      .def_property_readonly(
          "has_covariance", [](const Calibration& c) { return c.rig().has_covariance; },
          "False for a file without the calibration's covariance: sigma is then the pixels' only")
      .def("project", &Calibration::project, py::arg("camera"), py::arg("points_mm"),
           "Pixels (N x 2) of points in the master camera's frame (N x 3, mm); NaN where a point is not in "
           "front")
      .def("triangulate", &Calibration::triangulate, py::arg("observations"), py::arg("pixel_sigma") = 0.0,
           py::arg("calibration_uncertainty") = true,
           "Points (N x 3, mm, master frame) and their covariances (N x 3 x 3, mm^2) from {camera: N x 2 "
           "pixels} "
           "(NaN rows: not seen by that camera); pixel_sigma 0: the calibration's");
}
