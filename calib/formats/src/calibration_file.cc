#include "rigcal/calib/formats/calibration_file.h"

#include <Eigen/LU>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "rigcal/calib/formats/atomic_file.h"
#include "rigcal/calib/formats/format_error.h"
#include "yaml_io.h"

namespace rigcal {

namespace {

using yaml_io::Map;
using yaml_io::Value;

constexpr const char* kSigmaNames[10] = {"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3"};

// A spread or count-derived statistic: >= 0, or .nan when there was nothing to measure.
double statistic(const Value& v) {
  const double x = v.number_or_nonfinite();
  if (!(std::isnan(x) || x >= 0)) v.fail("must be >= 0 (or .nan)");
  return x;
}

Eigen::Vector3d vector3(const Value& v) {
  const std::vector<double> x = v.numbers(3, "a list of 3 numbers [x, y, z]");
  return {x[0], x[1], x[2]};
}

Eigen::Vector3d sigma3(const Value& v) {
  const std::vector<Value> items = v.sequence_of_size(3, "a list of 3 numbers [x, y, z]");
  return {statistic(items[0]), statistic(items[1]), statistic(items[2])};
}

Eigen::Matrix3d matrix3(const Value& v) {
  Eigen::Matrix3d m;
  const std::vector<Value> rows =
      v.sequence_of_size(3, "a 3x3 matrix as 3 rows [[a, b, c], [d, e, f], [g, h, i]]");
  for (int r = 0; r < 3; ++r) {
    const std::vector<double> row = rows[static_cast<std::size_t>(r)].numbers(3, "a row of 3 numbers");
    for (int c = 0; c < 3; ++c) m(r, c) = row[static_cast<std::size_t>(c)];
  }
  return m;
}

Eigen::Matrix3d rotation(const Value& v) {
  const Eigen::Matrix3d R = matrix3(v);
  // Written rotations are exact to the last bit; 1e-6 admits hand-edited files with 7 digits.
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() <= 0) {
    v.fail("must be a rotation matrix (orthonormal, determinant +1)");
  }
  return R;
}

Estimate parse_estimate(const Value& v) {
  const Map m = v.map({"value", "sigma", "estimated"});
  Estimate e;
  e.value = m.required("value").number();
  if (auto x = m.optional("sigma")) e.sigma = statistic(*x);
  if (auto x = m.optional("estimated")) e.estimated = x->boolean();
  return e;
}

ResidualStats parse_residuals(const Value& v) {
  const Map m = v.map({"rms_px", "mean_px", "std_px", "count", "outliers"});
  ResidualStats r;
  if (auto x = m.optional("rms_px")) r.rms_px = statistic(*x);
  if (auto x = m.optional("mean_px")) r.mean_px = statistic(*x);
  if (auto x = m.optional("std_px")) r.std_px = statistic(*x);
  if (auto x = m.optional("count")) r.count = x->integer_at_least(0);
  if (auto x = m.optional("outliers")) r.outliers = x->integer_at_least(0);
  return r;
}

std::string camera_name(const Value& v) {
  const std::string s = v.string();
  bool ok = !s.empty();
  for (char c : s) ok = ok && ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-');
  if (!ok) v.fail("must match [a-z0-9_-]+");
  return s;
}

CameraCalibration parse_camera_calibration(const Value& v, std::optional<Value>* name) {
  const Map m = v.map(
      {"name", "side", "image_size", "K", "dist", "R", "t_mm", "sigma", "residuals", "intrinsic_rms_px"});
  CameraCalibration c;
  name->emplace(m.required("name"));
  c.name = camera_name(**name);
  const Value side = m.required("side");
  const std::string s = side.string();
  if (s == "front") {
    c.side = Side::kFront;
  } else if (s == "back") {
    c.side = Side::kBack;
  } else {
    side.fail("must be one of front|back");
  }
  const std::vector<Value> size = m.required("image_size").sequence_of_size(2, "[width, height]");
  c.width = size[0].integer_in(1, 65535);
  c.height = size[1].integer_in(1, 65535);
  const Value K = m.required("K");
  c.K = matrix3(K);
  if (!(c.K(2, 0) == 0 && c.K(2, 1) == 0 && c.K(2, 2) == 1 && c.K(1, 0) == 0)) {
    K.fail("must be [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]");
  }
  if (!(c.K(0, 0) > 0 && c.K(1, 1) > 0)) K.fail("must have fx > 0 and fy > 0");
  const std::vector<double> dist = m.required("dist").numbers(5, "[k1, k2, p1, p2, k3]");
  for (std::size_t i = 0; i < 5; ++i) c.dist[i] = dist[i];
  c.R = rotation(m.required("R"));
  c.t_mm = vector3(m.required("t_mm"));
  if (auto x = m.optional("sigma")) {
    const Map sm =
        x->map({"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3", "rotation_deg", "t_mm"});
    for (std::size_t i = 0; i < 10; ++i) {
      if (auto y = sm.optional(kSigmaNames[i])) c.sigma.intrinsics[i] = statistic(*y);
    }
    if (auto y = sm.optional("rotation_deg")) c.sigma.rotation_deg = sigma3(*y);
    if (auto y = sm.optional("t_mm")) c.sigma.t_mm = sigma3(*y);
  }
  if (auto x = m.optional("residuals")) c.residuals = parse_residuals(*x);
  if (auto x = m.optional("intrinsic_rms_px")) c.intrinsic_rms_px = statistic(*x);
  return c;
}

SetResult parse_set(const Value& v) {
  const Map m = v.map({"id", "board_R", "board_t_mm", "rms_px", "count"});
  SetResult s;
  s.id = m.required("id").integer_in(0, 999999);
  s.board_R = rotation(m.required("board_R"));
  s.board_t_mm = vector3(m.required("board_t_mm"));
  if (auto x = m.optional("rms_px")) s.rms_px = statistic(*x);
  if (auto x = m.optional("count")) s.count = x->integer_at_least(0);
  return s;
}

Correlation parse_correlation(const Value& v) {
  const Map m = v.map({"a", "b", "value"});
  Correlation c;
  c.a = m.required("a").string();
  c.b = m.required("b").string();
  const Value value = m.required("value");
  // .nan: a parameter with zero variance. Rounding may put a perfect correlation a few ulps beyond 1.
  c.value = value.number_or_nonfinite();
  if (!(std::isnan(c.value) || std::abs(c.value) <= 1 + 1e-9)) value.fail("must be in [-1, 1] (or .nan)");
  return c;
}

RejectedViewRecord parse_rejected_view(const Value& v) {
  const Map m = v.map({"set", "camera", "kind", "rms_px", "reason"});
  RejectedViewRecord r;
  r.set = m.required("set").integer_in(0, 999999);
  r.camera = m.required("camera").string();
  if (auto x = m.optional("kind")) {
    const std::string kind = x->string();
    if (kind != "global" && kind != "intrinsic") x->fail("must be global or intrinsic");
    r.intrinsic = kind == "intrinsic";
  }
  r.rms_px = m.required("rms_px").number_at_least(0);
  if (auto x = m.optional("reason")) r.reason = x->string();
  return r;
}

CameraMoveRecord parse_camera_move(const Value& v) {
  const Map m = v.map({"camera", "between", "translation_mm", "rotation_deg"});
  CameraMoveRecord r;
  r.camera = m.required("camera").string();
  const Value between = m.required("between");
  const std::vector<Value> sets = between.sequence();
  if (sets.size() != 2) between.fail("must be two set ids [last before, first after]");
  r.last_set_before = sets[0].integer_in(0, 999999);
  r.first_set_after = sets[1].integer_in(0, 999999);
  r.translation_mm = m.required("translation_mm").number_at_least(0);
  r.rotation_deg = m.required("rotation_deg").number_at_least(0);
  return r;
}

ErrorFigures parse_error_figures(const Value& v, bool predicted) {
  const Map m = predicted ? v.map({"rms", "max", "predicted_rms"}) : v.map({"rms", "max"});
  ErrorFigures e;
  e.rms = statistic(m.required("rms"));
  e.max = statistic(m.required("max"));
  if (predicted) {
    if (auto x = m.optional("predicted_rms")) e.predicted_rms = statistic(*x);
  }
  return e;
}

// The figures of one pair or of all: the keys of docs/formats.md's validation_3d.
Validation3dFigures parse_validation_figures(const Map& m) {
  Validation3dFigures f;
  f.sets = m.required("sets").integer_at_least(0);
  f.lengths = m.required("lengths").integer_at_least(0);
  f.length_error_mm = parse_error_figures(m.required("length_error_mm"), true);
  f.shape_error_mm = parse_error_figures(m.required("shape_error_mm"), true);
  return f;
}

Validation3d parse_validation_3d(const Value& v, const std::map<std::string, int>& cameras) {
  const Map m = v.map({"pairs", "all", "held_out"});
  Validation3d out;
  for (const Value& item : m.required("pairs").sequence()) {
    const Map pm = item.map({"cameras", "sets", "lengths", "length_error_mm", "shape_error_mm"});
    const Value names = pm.required("cameras");
    const std::vector<Value> ab = names.sequence_of_size(2, "two camera names [a, b]");
    Validation3dPair pair;
    pair.a = ab[0].string();
    pair.b = ab[1].string();
    for (const Value& name : ab) {
      if (!cameras.count(name.string())) name.fail("must be one of the cameras");
    }
    pair.figures = parse_validation_figures(pm);
    out.pairs.push_back(pair);
  }
  out.all = parse_validation_figures(
      m.required("all").map({"sets", "lengths", "length_error_mm", "shape_error_mm"}));
  if (auto x = m.optional("held_out")) {
    out.held_out = parse_validation_figures(x->map({"sets", "lengths", "length_error_mm", "shape_error_mm"}));
  }
  return out;
}

// A covariance must be square in its parameters, symmetric and positive on its diagonal, or a
// measurement would carry a wrong uncertainty without a word.
bool known_parameter(const std::string& name, const std::map<std::string, int>& cameras) {
  if (name == "n" || name == "d") return true;
  const std::size_t dot = name.rfind('.');
  if (dot == std::string::npos || !cameras.count(name.substr(0, dot))) return false;
  const std::string p = name.substr(dot + 1);
  for (const char* pose : {"rx", "ry", "rz", "tx", "ty", "tz"}) {
    if (p == pose) return true;
  }
  for (const char* intrinsic : kSigmaNames) {
    if (p == intrinsic) return true;
  }
  return false;
}

ParameterCovariance parse_covariance(const Value& v, const std::map<std::string, int>& cameras) {
  const Map m = v.map({"noise_px", "view_field_px", "includes_intrinsics", "parameters", "matrix"});
  ParameterCovariance c;
  c.noise_px = m.required("noise_px").number_at_least(0);
  if (auto x = m.optional("view_field_px")) c.view_field_px = x->number_at_least(0);
  c.includes_intrinsics = m.required("includes_intrinsics").boolean();
  std::map<std::string, int> seen;
  for (const Value& name : m.required("parameters").sequence()) {
    c.parameters.push_back(name.nonempty_string());
    if (!known_parameter(c.parameters.back(), cameras)) {
      name.fail(
          "must be n, d or <camera>.<rx|ry|rz|tx|ty|tz|fx|fy|cx|cy|skew|k1|k2|p1|p2|k3> of a listed camera");
    }
    if (!seen.emplace(c.parameters.back(), name.line()).second) name.fail("must name each parameter once");
  }
  const std::size_t n = c.parameters.size();
  const Value matrix = m.required("matrix");
  const std::vector<Value> rows = matrix.sequence();
  if (rows.size() != n) {
    matrix.fail_plain("must have one row per parameter (" + std::to_string(n) + "), has " +
                      std::to_string(rows.size()));
  }
  c.matrix.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (std::size_t r = 0; r < n; ++r) {
    const std::vector<double> row = rows[r].numbers(n, "a row of " + std::to_string(n) + " numbers");
    for (std::size_t k = 0; k < n; ++k) {
      c.matrix(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = row[k];
    }
  }
  for (Eigen::Index r = 0; r < c.matrix.rows(); ++r) {
    if (c.matrix(r, r) < 0)
      rows[static_cast<std::size_t>(r)].fail_plain("has a negative variance on the diagonal");
    for (Eigen::Index k = 0; k < r; ++k) {
      const double scale = std::sqrt(c.matrix(r, r) * c.matrix(k, k));
      if (std::abs(c.matrix(r, k) - c.matrix(k, r)) > 1e-9 * scale + 1e-300) {
        rows[static_cast<std::size_t>(r)].fail_plain("is not symmetric with row " + std::to_string(k));
      }
    }
  }
  return c;
}

CalibrationInputs parse_inputs(const Value& v) {
  const Map m = v.map(
      {"session", "set_ids", "session_yaml_sha256", "rigcal_version", "intrinsics_file", "corners_file"});
  CalibrationInputs in;
  if (auto x = m.optional("session")) in.session = x->string();
  if (auto x = m.optional("set_ids")) {
    for (const Value& id : x->sequence()) in.set_ids.push_back(id.integer_in(0, 999999));
  }
  if (auto x = m.optional("session_yaml_sha256")) {
    in.session_yaml_sha256 = x->string();
    const std::string& h = in.session_yaml_sha256;
    bool ok = h.empty() || h.size() == 64;
    for (char c : h) ok = ok && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
    if (!ok) x->fail("must be 64 lower-case hex digits (or empty)");
  }
  if (auto x = m.optional("rigcal_version")) in.rigcal_version = x->string();
  if (auto x = m.optional("intrinsics_file")) in.intrinsics_file = x->string();
  if (auto x = m.optional("corners_file")) in.corners_file = x->string();
  return in;
}

void emit_matrix(YAML::Emitter& out, const Eigen::Matrix3d& m) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < 3; ++r) {
    const double row[3] = {m(r, 0), m(r, 1), m(r, 2)};
    yaml_io::emit_doubles_flow(out, row, 3);
  }
  out << YAML::EndSeq;
}

void emit_vector(YAML::Emitter& out, const Eigen::Vector3d& v) {
  yaml_io::emit_doubles_flow(out, v.data(), 3);
}

void emit_estimate(YAML::Emitter& out, const Estimate& e) {
  using namespace yaml_io;
  out << YAML::Flow << YAML::BeginMap;
  emit_key(out, "value");
  emit_double(out, e.value);
  emit_key(out, "sigma");
  emit_double(out, e.sigma);
  emit_key(out, "estimated");
  out << e.estimated;
  out << YAML::EndMap;
}

void emit_error_figures(YAML::Emitter& out, const ErrorFigures& e) {
  using namespace yaml_io;
  out << YAML::Flow << YAML::BeginMap;
  emit_key(out, "rms");
  emit_double(out, e.rms);
  emit_key(out, "max");
  emit_double(out, e.max);
  emit_key(out, "predicted_rms");
  emit_double(out, e.predicted_rms);
  out << YAML::EndMap;
}

void emit_validation_figures(YAML::Emitter& out, const Validation3dFigures& f) {
  using namespace yaml_io;
  emit_key(out, "sets");
  out << f.sets;
  emit_key(out, "lengths");
  out << f.lengths;
  emit_key(out, "length_error_mm");
  emit_error_figures(out, f.length_error_mm);
  emit_key(out, "shape_error_mm");
  emit_error_figures(out, f.shape_error_mm);
}

void emit_validation_3d(YAML::Emitter& out, const Validation3d& v) {
  using namespace yaml_io;
  out << YAML::BeginMap;
  emit_key(out, "pairs");
  out << YAML::BeginSeq;
  for (const Validation3dPair& p : v.pairs) {
    out << YAML::BeginMap;
    emit_key(out, "cameras");
    out << YAML::Flow << YAML::BeginSeq;
    emit_string(out, p.a);
    emit_string(out, p.b);
    out << YAML::EndSeq;
    emit_validation_figures(out, p.figures);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  emit_key(out, "all");
  out << YAML::BeginMap;
  emit_validation_figures(out, v.all);
  out << YAML::EndMap;
  if (v.held_out) {
    emit_key(out, "held_out");
    out << YAML::BeginMap;
    emit_validation_figures(out, *v.held_out);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

void emit_covariance(YAML::Emitter& out, const ParameterCovariance& c) {
  using namespace yaml_io;
  out << YAML::BeginMap;
  emit_key(out, "noise_px");
  emit_double(out, c.noise_px);
  emit_key(out, "view_field_px");
  emit_double(out, c.view_field_px);
  emit_key(out, "includes_intrinsics");
  out << c.includes_intrinsics;
  emit_key(out, "parameters");
  out << YAML::Flow << YAML::BeginSeq;
  for (const std::string& name : c.parameters) emit_string(out, name);
  out << YAML::EndSeq;
  emit_key(out, "matrix");
  out << YAML::BeginSeq;
  for (Eigen::Index r = 0; r < c.matrix.rows(); ++r) {
    const Eigen::VectorXd row = c.matrix.row(r).transpose();
    emit_doubles_flow(out, row.data(), static_cast<std::size_t>(row.size()));
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
}

void emit_residuals(YAML::Emitter& out, const ResidualStats& r) {
  using namespace yaml_io;
  out << YAML::Flow << YAML::BeginMap;
  emit_key(out, "rms_px");
  emit_double(out, r.rms_px);
  emit_key(out, "mean_px");
  emit_double(out, r.mean_px);
  emit_key(out, "std_px");
  emit_double(out, r.std_px);
  emit_key(out, "count");
  out << r.count;
  emit_key(out, "outliers");
  out << r.outliers;
  out << YAML::EndMap;
}

}  // namespace

std::string calibration_to_yaml(const CalibrationResult& result) {
  using namespace yaml_io;
  YAML::Emitter out;
  out << YAML::BeginMap;
  emit_key(out, "master");
  emit_string(out, result.master);
  emit_key(out, "glass");
  out << YAML::BeginMap;
  emit_key(out, "thickness_mm");
  emit_estimate(out, result.thickness_mm);
  emit_key(out, "refractive_index");
  emit_estimate(out, result.refractive_index);
  out << YAML::EndMap;

  emit_key(out, "cameras");
  out << YAML::BeginSeq;
  for (const CameraCalibration& c : result.cameras) {
    out << YAML::BeginMap;
    emit_key(out, "name");
    emit_string(out, c.name);
    emit_key(out, "side");
    out << to_string(c.side);
    emit_key(out, "image_size");
    out << YAML::Flow << YAML::BeginSeq << c.width << c.height << YAML::EndSeq;
    emit_key(out, "K");
    emit_matrix(out, c.K);
    emit_key(out, "dist");
    emit_doubles_flow(out, c.dist.data(), c.dist.size());
    emit_key(out, "R");
    emit_matrix(out, c.R);
    emit_key(out, "t_mm");
    emit_vector(out, c.t_mm);
    emit_key(out, "sigma");
    out << YAML::BeginMap;
    for (std::size_t i = 0; i < 10; ++i) {
      emit_key(out, kSigmaNames[i]);
      emit_double(out, c.sigma.intrinsics[i]);
    }
    emit_key(out, "rotation_deg");
    emit_vector(out, c.sigma.rotation_deg);
    emit_key(out, "t_mm");
    emit_vector(out, c.sigma.t_mm);
    out << YAML::EndMap;
    emit_key(out, "residuals");
    emit_residuals(out, c.residuals);
    emit_key(out, "intrinsic_rms_px");
    emit_double(out, c.intrinsic_rms_px);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  emit_key(out, "residuals");
  emit_residuals(out, result.residuals);

  emit_key(out, "sets");
  out << YAML::BeginSeq;
  for (const SetResult& s : result.sets) {
    out << YAML::BeginMap;
    emit_key(out, "id");
    out << s.id;
    emit_key(out, "board_R");
    emit_matrix(out, s.board_R);
    emit_key(out, "board_t_mm");
    emit_vector(out, s.board_t_mm);
    emit_key(out, "rms_px");
    emit_double(out, s.rms_px);
    emit_key(out, "count");
    out << s.count;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  emit_key(out, "correlations");
  out << YAML::BeginSeq;
  for (const Correlation& c : result.correlations) {
    out << YAML::Flow << YAML::BeginMap;
    emit_key(out, "a");
    emit_string(out, c.a);
    emit_key(out, "b");
    emit_string(out, c.b);
    emit_key(out, "value");
    emit_double(out, c.value);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  emit_key(out, "rejected_views");
  out << YAML::BeginSeq;
  for (const RejectedViewRecord& v : result.rejected_views) {
    out << YAML::BeginMap;
    emit_key(out, "set");
    out << v.set;
    emit_key(out, "camera");
    emit_string(out, v.camera);
    emit_key(out, "kind");
    emit_string(out, v.intrinsic ? "intrinsic" : "global");
    emit_key(out, "rms_px");
    emit_double(out, v.rms_px);
    emit_key(out, "reason");
    emit_string(out, v.reason);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  emit_key(out, "camera_moves");
  out << YAML::BeginSeq;
  for (const CameraMoveRecord& m : result.camera_moves) {
    out << YAML::BeginMap;
    emit_key(out, "camera");
    emit_string(out, m.camera);
    emit_key(out, "between");
    out << YAML::Flow << YAML::BeginSeq << m.last_set_before << m.first_set_after << YAML::EndSeq;
    emit_key(out, "translation_mm");
    emit_double(out, m.translation_mm);
    emit_key(out, "rotation_deg");
    emit_double(out, m.rotation_deg);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;

  if (result.validation_3d) {
    emit_key(out, "validation_3d");
    emit_validation_3d(out, *result.validation_3d);
  }

  emit_key(out, "inputs");
  out << YAML::BeginMap;
  emit_key(out, "session");
  emit_string(out, result.inputs.session);
  emit_key(out, "set_ids");
  out << YAML::Flow << YAML::BeginSeq;
  for (int id : result.inputs.set_ids) out << id;
  out << YAML::EndSeq;
  emit_key(out, "session_yaml_sha256");
  emit_string(out, result.inputs.session_yaml_sha256);
  emit_key(out, "rigcal_version");
  emit_string(out, result.inputs.rigcal_version);
  emit_key(out, "intrinsics_file");
  emit_string(out, result.inputs.intrinsics_file);
  emit_key(out, "corners_file");
  emit_string(out, result.inputs.corners_file);
  out << YAML::EndMap;
  if (result.covariance) {
    emit_key(out, "covariance");
    emit_covariance(out, *result.covariance);
  }
  out << YAML::EndMap;
  return finish(out);
}

CalibrationResult parse_calibration(const std::string& yaml_text, const std::string& source_name) {
  const Value doc = yaml_io::parse_document(yaml_text, source_name);
  const Map top = doc.map({"master", "glass", "cameras", "residuals", "sets", "correlations",
                           "rejected_views", "camera_moves", "validation_3d", "inputs", "covariance"});
  CalibrationResult r;
  const Value master = top.required("master");
  r.master = camera_name(master);
  const Map glass = top.required("glass").map({"thickness_mm", "refractive_index"});
  r.thickness_mm = parse_estimate(glass.required("thickness_mm"));
  r.refractive_index = parse_estimate(glass.required("refractive_index"));

  const Value cameras = top.required("cameras");
  const std::vector<Value> items = cameras.sequence();
  if (items.empty()) cameras.fail("must list at least one camera");
  std::map<std::string, int> lines;
  for (const Value& item : items) {
    std::optional<Value> name;
    r.cameras.push_back(parse_camera_calibration(item, &name));
    const auto [it, inserted] = lines.emplace(r.cameras.back().name, name->line());
    if (!inserted) name->fail("must be unique (first used on line " + std::to_string(it->second) + ")");
  }
  if (!lines.count(r.master)) master.fail("must be one of the cameras");

  if (auto x = top.optional("residuals")) r.residuals = parse_residuals(*x);
  if (auto x = top.optional("sets")) {
    for (const Value& item : x->sequence()) r.sets.push_back(parse_set(item));
  }
  if (auto x = top.optional("correlations")) {
    for (const Value& item : x->sequence()) r.correlations.push_back(parse_correlation(item));
  }
  if (auto x = top.optional("rejected_views")) {
    for (const Value& item : x->sequence()) r.rejected_views.push_back(parse_rejected_view(item));
  }
  if (auto x = top.optional("camera_moves")) {
    for (const Value& item : x->sequence()) r.camera_moves.push_back(parse_camera_move(item));
  }
  if (auto x = top.optional("validation_3d")) r.validation_3d = parse_validation_3d(*x, lines);
  if (auto x = top.optional("inputs")) r.inputs = parse_inputs(*x);
  if (auto x = top.optional("covariance")) r.covariance = parse_covariance(*x, lines);
  return r;
}

CalibrationResult load_calibration(const std::string& path) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::system_error& e) {
    throw FormatError(path, 0, "", "cannot read the calibration file: " + e.code().message());
  }
  return parse_calibration(text, path);
}

void save_calibration(const std::string& path, const CalibrationResult& result) {
  write_file_atomically(path, calibration_to_yaml(result));
}

}  // namespace rigcal
