// The proheart Python module: the library (lib/*) with numpy arrays in and out.
//
//   import proheart
//   img, spacing, affine = proheart.read_image("labels.nii.gz")       # img[i, j, k], x fastest
//   model = proheart.mesh_from_image("labels.nii.gz", labels=[1])      # dict: points, tets, ...
//   run = proheart.simulate(model, {"ep_model": "eikonal"})           # activation_time_ms, ...
//   motion = proheart.analyse_motion(model, times_ms, displacements)  # lv EF, volumes, twist
//
// Conventions:
// - Images are numpy arrays indexed [i, j, k] (x, y, z index order, as nibabel's get_fdata()
//   gives them), with the 4x4 index -> world affine (NIfTI RAS, mm) and the spacing (mm).
// - A heart model is a dict with the datasets of the .h5 (io/heart_model_io.h): points (N x 3
//   float64, mm), tets (M x 4 int32), labels, aha (M int32, empty when absent), fibres, sheets
//   (M x 3 float64, empty (0 x 3) when absent), surfaces (name -> F x 3 int32) and metadata
//   (a dict, the file's JSON metadata).
// - Scenes are dicts with the keys of the scene files (ep/scene.h, mechanics/scene.h), read by
//   the same parsers as simulate-heart.
// - Errors: proheart::InputError -> proheart.InputError (a ValueError) with .file and .field;
//   proheart::NumericalError -> proheart.NumericalError (a RuntimeError); anything else ->
//   RuntimeError.

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/motion_analysis.h"
#include "anatomy/anatomy.h"
#include "anatomy/atlas_alignment.h"
#include "core/error.h"
#include "core/log.h"
#include "core/scene_json.h"
#include "ep/eikonal.h"
#include "ep/monodomain.h"
#include "ep/scene.h"
#include "image/components.h"
#include "image/cine.h"
#include "image/image_io.h"
#include "image/morphology.h"
#include "image/threshold.h"
#include "io/heart_model_io.h"
#include "io/time_series.h"
#include "mechanics/scene.h"
#include "segmentation/segment.h"
#include "surface/decimate.h"
#include "surface/marching_cubes.h"
#include "surface/smoothing.h"
#include "tetmesh/mesh_from_image.h"
#include "tetmesh/quality.h"
#include "tetmesh/tetrahedralize.h"
#include "tetmesh/vtu_io.h"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace proheart;
using nlohmann::json;

namespace {

PyObject* g_input_error = nullptr;
PyObject* g_numerical_error = nullptr;

py::str utf8(const std::string& s) {
  return py::reinterpret_steal<py::str>(PyUnicode_DecodeUTF8(s.data(), static_cast<Py_ssize_t>(s.size()), "replace"));
}

// ---------------------------------------------------------------- JSON <-> Python (through json)

py::object json_to_py(const json& j) {
  return py::module_::import("json").attr("loads")(utf8(j.dump(-1, ' ', false, json::error_handler_t::replace)));
}

json py_to_json(const py::handle& obj, const std::string& source, const std::string& field) {
  std::string text;
  try {
    text = py::module_::import("json").attr("dumps")(obj).cast<std::string>();
  } catch (const py::error_already_set& e) {
    throw InputError(source, field, std::string("not representable as JSON: ") + e.what());
  }
  return parse_scene_text(text, source);
}

// ---------------------------------------------------------------- arrays

template <class T>
py::array_t<T> array_2d(const T* data, Eigen::Index rows, Eigen::Index cols) {
  py::array_t<T> a({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
  if (rows * cols > 0) std::memcpy(a.mutable_data(), data, sizeof(T) * static_cast<std::size_t>(rows * cols));
  return a;
}
py::array_t<double> to_numpy(const Points& p) { return array_2d(p.data(), p.rows(), 3); }
py::array_t<int> to_numpy(const Triangles& t) { return array_2d(t.data(), t.rows(), 3); }
py::array_t<int> to_numpy(const Tetrahedra& t) { return array_2d(t.data(), t.rows(), 4); }
template <class T>
py::array_t<T> to_numpy(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), sizeof(T) * v.size());
  return a;
}
py::array_t<double> to_numpy(const Eigen::VectorXd& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  if (v.size()) std::memcpy(a.mutable_data(), v.data(), sizeof(double) * static_cast<std::size_t>(v.size()));
  return a;
}

bool is_none_or_empty(const py::handle& h) {
  if (h.is_none()) return true;
  return py::len(h) == 0;
}

/// Rows x cols float64 matrix from any array-like; InputError naming `field` on a wrong shape.
template <class M>
M matrix_from(const py::handle& obj, int cols, const std::string& source, const std::string& field) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  PROHEART_REQUIRE(a, source, field, "expected an array of numbers");
  if (a.ndim() == 1 && a.shape(0) == 0) return M(0, cols);
  PROHEART_REQUIRE(a.ndim() == 2 && a.shape(1) == cols, source, field,
                   "expected an array of shape (n, " << cols << "), got " << a.ndim() << " dimensions"
                                                     << (a.ndim() >= 2 ? " of width " + std::to_string(a.shape(1)) : ""));
  M m(a.shape(0), cols);
  std::memcpy(m.data(), a.data(), sizeof(double) * static_cast<std::size_t>(a.size()));
  return m;
}

/// Integer matrix (tets, triangles) from any integer array-like; values must fit int.
template <class M>
M index_matrix_from(const py::handle& obj, int cols, const std::string& source, const std::string& field) {
  py::array_t<long long, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  PROHEART_REQUIRE(a, source, field, "expected an array of integers");
  if (a.ndim() == 1 && a.shape(0) == 0) return M(0, cols);
  PROHEART_REQUIRE(a.ndim() == 2 && a.shape(1) == cols, source, field,
                   "expected an integer array of shape (n, " << cols << "), got " << a.ndim() << " dimensions");
  M m(a.shape(0), cols);
  const long long* d = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    PROHEART_REQUIRE(d[i] >= std::numeric_limits<int>::min() && d[i] <= std::numeric_limits<int>::max(), source,
                     field, "entry " << i << " (" << d[i] << ") does not fit a 32-bit index");
    m.data()[i] = static_cast<int>(d[i]);
  }
  return m;
}

std::vector<int> int_vector_from(const py::handle& obj, const std::string& source, const std::string& field) {
  if (obj.is_none()) return {};
  py::array_t<long long, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  PROHEART_REQUIRE(a && a.ndim() == 1, source, field, "expected a 1-D array of integers");
  std::vector<int> v(static_cast<std::size_t>(a.size()));
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    PROHEART_REQUIRE(a.data()[i] >= std::numeric_limits<int>::min() && a.data()[i] <= std::numeric_limits<int>::max(),
                     source, field, "entry " << i << " does not fit a 32-bit integer");
    v[static_cast<std::size_t>(i)] = static_cast<int>(a.data()[i]);
  }
  return v;
}

// ---------------------------------------------------------------- heart models

py::dict model_to_dict(const HeartModel& m) {
  py::dict d;
  d["points"] = to_numpy(m.mesh.points);
  d["tets"] = to_numpy(m.mesh.tets);
  d["labels"] = to_numpy(m.labels);
  d["aha"] = to_numpy(m.aha);
  d["fibres"] = to_numpy(m.fibres);
  d["sheets"] = to_numpy(m.sheets);
  py::dict s;
  for (const auto& [name, tri] : m.surfaces) s[utf8(name)] = to_numpy(tri);
  d["surfaces"] = s;
  d["metadata"] = json_to_py(m.metadata);
  return d;
}

/// A model dict -> HeartModel, shapes and indices checked (InputError naming `source` and the key).
HeartModel model_from_dict(const py::dict& d, const std::string& source) {
  HeartModel m;
  for (const char* k : {"points", "tets"})
    PROHEART_REQUIRE(d.contains(k), source, k, "missing (a model dict has points and tets)");
  static const std::set<std::string> known{"points", "tets", "labels", "aha", "fibres", "sheets", "surfaces", "metadata"};
  for (const auto& item : d) {
    const std::string k = py::str(item.first).cast<std::string>();
    PROHEART_REQUIRE(known.count(k), source, k, "unknown key (expected points, tets, labels, aha, fibres, sheets, "
                                                "surfaces, metadata)");
  }
  m.mesh.points = matrix_from<Points>(d["points"], 3, source, "points");
  m.mesh.tets = index_matrix_from<Tetrahedra>(d["tets"], 4, source, "tets");
  PROHEART_REQUIRE(m.mesh.points.allFinite(), source, "points", "non-finite coordinates");
  PROHEART_REQUIRE(m.mesh.points.rows() > 0, source, "points", "no points");
  PROHEART_REQUIRE(m.mesh.tets.rows() > 0, source, "tets", "no tetrahedra");
  check_read_tets(m.mesh, source, "tets");
  const Eigen::Index nt = m.mesh.tets.rows();
  auto per_tet = [&](const char* key, std::vector<int>& out) {
    if (!d.contains(key) || is_none_or_empty(d[key])) return;
    out = int_vector_from(d[key], source, key);
    PROHEART_REQUIRE(static_cast<Eigen::Index>(out.size()) == nt, source, key,
                     "expected " << nt << " values (one per tet), got " << out.size());
  };
  per_tet("labels", m.labels);
  per_tet("aha", m.aha);
  for (std::size_t t = 0; t < m.aha.size(); ++t)
    PROHEART_REQUIRE(m.aha[t] >= 0 && m.aha[t] <= 17, source, "aha", "tet " << t << ": AHA segment " << m.aha[t]
                                                                            << ", expected 0..17");
  auto dirs = [&](const char* key, Points& out) {
    if (!d.contains(key) || is_none_or_empty(d[key])) return;
    out = matrix_from<Points>(d[key], 3, source, key);
    PROHEART_REQUIRE(out.rows() == 0 || out.rows() == nt, source, key,
                     "expected " << nt << " rows (one per tet), got " << out.rows());
  };
  dirs("fibres", m.fibres);
  dirs("sheets", m.sheets);
  if (d.contains("surfaces") && !d["surfaces"].is_none()) {
    PROHEART_REQUIRE(py::isinstance<py::dict>(d["surfaces"]), source, "surfaces", "expected a dict name -> F x 3 array");
    for (const auto& item : d["surfaces"].cast<py::dict>()) {
      const std::string name = py::str(item.first).cast<std::string>();
      const std::string field = "surfaces." + name;
      Triangles t = index_matrix_from<Triangles>(item.second, 3, source, field);
      for (Eigen::Index i = 0; i < t.size(); ++i)
        PROHEART_REQUIRE(t.data()[i] >= 0 && t.data()[i] < m.mesh.points.rows(), source, field,
                         "refers to point " << t.data()[i] << ", out of range [0, " << m.mesh.points.rows() << ")");
      m.surfaces[name] = std::move(t);
    }
  }
  if (d.contains("metadata") && !d["metadata"].is_none()) {
    PROHEART_REQUIRE(py::isinstance<py::dict>(d["metadata"]), source, "metadata", "expected a dict");
    m.metadata = py_to_json(d["metadata"], source, "metadata");
  }
  return m;
}

bool is_path(const py::handle& h) {
  return py::isinstance<py::str>(h) || py::isinstance(h, py::module_::import("os").attr("PathLike"));
}

/// A model given as a path (.h5/.xdmf) or a dict; `source` gets the name errors use.
HeartModel model_from(const py::object& obj, std::string& source) {
  if (is_path(obj)) {
    source = obj.cast<fs::path>().string();
    return read_heart_model(source);
  }
  if (py::isinstance<py::dict>(obj)) {
    source = "model";
    return model_from_dict(obj.cast<py::dict>(), source);
  }
  throw InputError("model", "", "expected a heart-model path (.h5/.xdmf) or a dict (points, tets, ...)");
}

// ---------------------------------------------------------------- images

template <class T>
py::tuple image_to_py(const Image3<T>& img) {
  const std::vector<py::ssize_t> shape{img.nx(), img.ny(), img.nz()};
  py::array_t<T, py::array::f_style> a(shape);  // x fastest: Fortran order of [i, j, k]
  if (img.size()) std::memcpy(a.mutable_data(), img.data(), sizeof(T) * img.size());
  const Vec3 sp = img.spacing();
  py::array_t<double> spacing(3);
  for (int i = 0; i < 3; ++i) spacing.mutable_data()[i] = sp[i];
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> A = img.affine();
  return py::make_tuple(a, spacing, array_2d(A.data(), 4, 4));
}

Mat4 affine_from(const py::handle& affine, const py::handle& spacing) {
  if (!affine.is_none()) {
    const auto A = matrix_from<Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>>(affine, 4, "affine", "affine");
    PROHEART_REQUIRE(A.rows() == 4, "affine", "affine", "expected a 4 x 4 matrix, got " << A.rows() << " rows");
    PROHEART_REQUIRE(A.allFinite(), "affine", "affine", "non-finite entries");
    return A;
  }
  Mat4 A = Mat4::Identity();
  if (!spacing.is_none()) {
    const auto s = spacing.cast<std::vector<double>>();
    PROHEART_REQUIRE(s.size() == 3, "spacing", "spacing", "expected 3 values (mm), got " << s.size());
    for (int i = 0; i < 3; ++i) A(i, i) = s[static_cast<std::size_t>(i)];
  }
  return A;
}

template <class T>
void write_image_as(const fs::path& path, const py::array& arr, const Mat4& affine, bool nifti2) {
  auto a = py::array_t<T, py::array::f_style | py::array::forcecast>::ensure(arr);
  PROHEART_REQUIRE(a && a.ndim() == 3, path.string(), "array", "expected a 3-D array indexed [i, j, k]");
  ImageGeometry g;
  g.dims = Vec3i(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(2)));
  g.affine = affine;
  Image3<T> img(g);
  if (img.size()) std::memcpy(img.data(), a.data(), sizeof(T) * img.size());
  NiftiWriteOptions o;
  o.nifti2 = nifti2;
  write_image(img, path, o);
}

// ---------------------------------------------------------------- time series

py::dict series_to_dict(const TimeSeries& s) {
  py::dict d;
  d["points"] = to_numpy(s.mesh.points);
  d["tets"] = to_numpy(s.mesh.tets);
  d["times_ms"] = to_numpy(s.times_ms);
  const auto n = s.mesh.points.rows();
  if (!s.displacement.empty()) {
    py::array_t<double> u({static_cast<py::ssize_t>(s.displacement.size()), static_cast<py::ssize_t>(n), py::ssize_t{3}});
    for (std::size_t k = 0; k < s.displacement.size(); ++k)
      std::memcpy(u.mutable_data() + k * static_cast<std::size_t>(n) * 3, s.displacement[k].data(),
                  sizeof(double) * static_cast<std::size_t>(n) * 3);
    d["displacement"] = u;
  } else {
    d["displacement"] = py::none();
  }
  auto fields = [](const std::map<std::string, std::vector<Eigen::VectorXd>>& f) {
    py::dict out;
    for (const auto& [name, steps] : f) {
      const py::ssize_t len = steps.empty() ? 0 : steps[0].size();
      py::array_t<double> a({static_cast<py::ssize_t>(steps.size()), len});
      for (std::size_t k = 0; k < steps.size(); ++k)
        std::memcpy(a.mutable_data() + k * static_cast<std::size_t>(len), steps[k].data(), sizeof(double) * static_cast<std::size_t>(len));
      out[utf8(name)] = a;
    }
    return out;
  };
  d["point_fields"] = fields(s.point_fields);
  d["cell_fields"] = fields(s.cell_fields);
  py::dict st;
  for (const auto& [name, v] : s.static_point_fields) st[utf8(name)] = to_numpy(v);
  d["static"] = st;
  d["metadata"] = json_to_py(s.metadata);
  return d;
}

/// JSON lists of numbers -> numpy arrays, recursively through objects (lists of strings stay).
py::object json_arrays_to_numpy(const json& j) {
  if (j.is_object()) {
    py::dict d;
    for (auto it = j.begin(); it != j.end(); ++it) d[utf8(it.key())] = json_arrays_to_numpy(it.value());
    return d;
  }
  if (j.is_array() && !j.empty() && std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_number(); })) {
    std::vector<double> v;
    for (const auto& e : j) v.push_back(e.get<double>());
    return to_numpy(v);
  }
  return json_to_py(j);
}

// ---------------------------------------------------------------- simulate

py::dict simulate(const py::object& model_obj, const py::object& scene_obj, const std::string& scene_source_in,
                  bool frames) {
  // 1. Scene: as simulate-heart reads it (lib/ep/scene.h, lib/mechanics/scene.h).
  std::string scene_source = scene_source_in;
  json scene_json;
  if (is_path(scene_obj)) {
    scene_source = scene_obj.cast<fs::path>().string();
    scene_json = load_scene_json(scene_source);
  } else if (py::isinstance<py::dict>(scene_obj)) {
    scene_json = py_to_json(scene_obj, scene_source, "");
  } else {
    throw InputError(scene_source, "", "expected a scene dict or the path of a scene JSON file");
  }
  EpScene scene = parse_ep_scene(scene_json, scene_source, mechanics_scene_keys());
  const MechanicsScene mech = parse_mechanics_scene(scene_json, scene_source);
  const bool mechanics = mech.model != MechanicsModel::none;
  if (mechanics && !scene_json.contains("duration_ms")) scene.duration_ms = 800;  // one heartbeat
  PROHEART_REQUIRE(!(mech.model == MechanicsModel::active && scene.ep_model == EpModelKind::none), scene_source,
                   "mechanics", "active mechanics need an activation: ep_model aliev-panfilov or eikonal");

  // 2. Model.
  std::string model_source;
  const HeartModel model = model_from(model_obj, model_source);
  const TetMesh& mesh = model.mesh;
  const Eigen::Index n = mesh.point_count();

  py::dict out;
  out["ep_model"] = ep_model_name(scene.ep_model);
  out["mechanics"] = mechanics_model_name(mech.model);
  std::vector<double> act(static_cast<std::size_t>(n), -1.0), rep(static_cast<std::size_t>(n), -1.0),
      apd(static_cast<std::size_t>(n), -1.0);
  json summary = json::object();
  std::vector<std::vector<float>> ep_frames;
  std::vector<double> ep_frame_times;
  if (scene.ep_model == EpModelKind::none && !mechanics) {
    summary["ep_model"] = "none";
    out["activation_time_ms"] = to_numpy(act);
    out["repolarisation_time_ms"] = to_numpy(rep);
    out["apd_ms"] = to_numpy(apd);
    out["summary"] = json_to_py(summary);
    return out;
  }

  // 3. What the scene builds on this model, then 4. the run.
  std::optional<EpSetup> setup;
  {
    py::gil_scoped_release release;
    setup = build_ep_setup(scene, mesh, model.surfaces, model.labels, model.fibres, model_source);
    summary = ep_setup_summary(*setup);
    if (scene.ep_model == EpModelKind::eikonal) {
      const EikonalResult R = eikonal_activation(mesh, setup->eikonal, model_source);
      act = R.activation_ms;
      summary["wall_ms"] = R.wall_ms;
    } else if (scene.ep_model == EpModelKind::aliev_panfilov) {
      const MonodomainSolver solver(mesh, setup->monodomain, model_source);
      EpRunSettings rs = setup->run;
      rs.progress = false;
      EpResult R = solver.run(rs);
      for (Eigen::Index i = 0; i < n; ++i) {
        act[static_cast<std::size_t>(i)] = R.activation_ms[i];
        rep[static_cast<std::size_t>(i)] = R.repolarisation_ms[i];
        apd[static_cast<std::size_t>(i)] = R.apd_ms[i];
      }
      summary["steps"] = R.steps;
      summary["wall_ms"] = R.wall_ms;
      ep_frames = std::move(R.frames_u);
      ep_frame_times = std::move(R.frame_times_ms);
    }
  }
  if (frames && !ep_frames.empty()) {
    py::array_t<float> u({static_cast<py::ssize_t>(ep_frames.size()), static_cast<py::ssize_t>(n)});
    for (std::size_t k = 0; k < ep_frames.size(); ++k)
      std::memcpy(u.mutable_data() + k * static_cast<std::size_t>(n), ep_frames[k].data(), sizeof(float) * static_cast<std::size_t>(n));
    out["u"] = u;
    out["u_times_ms"] = to_numpy(ep_frame_times);
  }

  // 5. Mechanics: the beat driven by the activation.
  if (mechanics) {
    DepolarisationIntervals iv;
    if (scene.ep_model == EpModelKind::aliev_panfilov) {
      iv.activation_ms = act;
      iv.repolarisation_ms = rep;
      iv.source = "aliev-panfilov (threshold crossings of u)";
    } else {
      iv = intervals_from_activation(act, scene.apd_ms);
    }
    HeartGeometry heart;
    heart.mesh = &mesh;
    heart.surfaces = model.surfaces;
    heart.source = model_source;
    std::vector<double> frame_times;
    std::vector<Points> disp;
    std::vector<std::vector<double>> sigma;
    auto frame = [&](const BeatFrame& f) {
      if (!frames) return;
      frame_times.push_back(f.time_ms);
      disp.push_back(f.displacement);
      sigma.push_back(f.sigma_kPa);
    };
    std::optional<MechanicsRun> mr;
    {
      py::gil_scoped_release release;
      mr = run_mechanics_scene(mech, heart, model.fibres, model.labels, model.aha, iv, scene.duration_ms,
                               scene.save_interval_ms, frame);
    }
    summary["mechanics"] = mr->summary;
    for (const auto& b : mr->built) summary["built"].push_back(b);
    py::dict beat = json_arrays_to_numpy(beat_record_json(mr->beat));
    beat["lv_ef_percent"] = mr->beat.lv_ef_percent;
    if (!mr->beat.rv_volume_mm3.empty()) beat["rv_ef_percent"] = mr->beat.rv_ef_percent;
    beat["sigma0_kPa"] = mr->sigma0_kPa;
    out["beat"] = beat;
    if (frames) {
      out["times_ms"] = to_numpy(frame_times);
      py::array_t<double> u({static_cast<py::ssize_t>(disp.size()), static_cast<py::ssize_t>(n), py::ssize_t{3}});
      for (std::size_t k = 0; k < disp.size(); ++k)
        std::memcpy(u.mutable_data() + k * static_cast<std::size_t>(n) * 3, disp[k].data(), sizeof(double) * static_cast<std::size_t>(n) * 3);
      out["displacement"] = u;
      const py::ssize_t m = mesh.tet_count();
      py::array_t<double> s({static_cast<py::ssize_t>(sigma.size()), m});
      for (std::size_t k = 0; k < sigma.size(); ++k)
        std::memcpy(s.mutable_data() + k * static_cast<std::size_t>(m), sigma[k].data(), sizeof(double) * static_cast<std::size_t>(m));
      out["sigma_c_kPa"] = s;
    }
  }
  const ActivationStats stats = activation_stats(std::span<const double>(act.data(), act.size()));
  summary["activated_nodes"] = stats.activated;
  summary["nodes"] = n;
  summary["total_activation_time_ms"] = stats.total_ms;
  out["activation_time_ms"] = to_numpy(act);
  out["repolarisation_time_ms"] = to_numpy(rep);
  out["apd_ms"] = to_numpy(apd);
  out["summary"] = json_to_py(summary);
  return out;
}

// ---------------------------------------------------------------- motion analysis

py::dict analyse_motion_py(const py::object& model_obj, const py::handle& times, const py::handle& displacements,
                           std::pair<double, double> level_bounds, const std::string& twist_surface,
                           const std::string& radial_surface, double min_radius_fraction, bool strain,
                           bool thickness) {
  std::string model_source;
  const HeartModel model = model_from(model_obj, model_source);
  HeartMotion motion;
  motion.mesh = model.mesh;
  motion.aha = model.aha;
  motion.surfaces = model.surfaces;
  motion.model_file = model_source;
  motion.series_file = "displacements";
  py::array_t<double, py::array::c_style | py::array::forcecast> t;
  try {
    t = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(times);
  } catch (const py::error_already_set&) {
  }
  PROHEART_REQUIRE(t && t.ndim() == 1, "times_ms", "times_ms", "expected a 1-D array of frame times (ms)");
  motion.times_ms.assign(t.data(), t.data() + t.size());
  py::array_t<double, py::array::c_style | py::array::forcecast> u;
  try {
    u = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(displacements);
  } catch (const py::error_already_set&) {
  }
  PROHEART_REQUIRE(u && u.ndim() == 3 && u.shape(2) == 3, "displacements", "displacements",
                   "expected an array of shape (frames, nodes, 3) (mm)");
  PROHEART_REQUIRE(u.shape(0) == t.size(), "displacements", "displacements",
                   u.shape(0) << " frames of displacement for " << t.size() << " times");
  const auto nn = u.shape(1);
  for (py::ssize_t k = 0; k < u.shape(0); ++k) {
    Points p(nn, 3);
    std::memcpy(p.data(), u.data() + k * nn * 3, sizeof(double) * static_cast<std::size_t>(nn) * 3);
    motion.displacements.push_back(std::move(p));
  }
  MotionAnalysisParams params;
  params.level_bounds = {level_bounds.first, level_bounds.second};
  params.twist_surface = twist_surface;
  params.radial_surface = radial_surface;
  params.min_radius_fraction = min_radius_fraction;
  params.strain = strain;
  params.thickness = thickness;
  std::optional<MotionAnalysis> a;
  {
    py::gil_scoped_release release;
    a = analyse_motion(motion, params);
  }
  py::dict d = json_arrays_to_numpy(to_json(*a));
  // The headline measures at the top level.
  d["lv_ef_percent"] = a->lv.ef_percent;
  d["lv_edv_ml"] = a->lv.edv_mm3 / 1000.0;
  d["lv_esv_ml"] = a->lv.esv_mm3 / 1000.0;
  std::vector<double> lv_ml(a->lv_volume_mm3.size());
  for (std::size_t i = 0; i < lv_ml.size(); ++i) lv_ml[i] = a->lv_volume_mm3[i] / 1000.0;
  d["lv_volume_ml"] = to_numpy(lv_ml);
  if (!a->rv_volume_mm3.empty()) {
    std::vector<double> rv_ml(a->rv_volume_mm3.size());
    for (std::size_t i = 0; i < rv_ml.size(); ++i) rv_ml[i] = a->rv_volume_mm3[i] / 1000.0;
    d["rv_volume_ml"] = to_numpy(rv_ml);
    d["rv_ef_percent"] = a->rv.ef_percent;
  }
  if (const LevelCurves* tw = a->level_curves(a->twist_surface)) {
    d["twist_deg"] = to_numpy(tw->twist_deg);
    d["peak_twist_deg"] = tw->peak_twist.value;
    d["peak_twist_time_ms"] = tw->peak_twist.time_ms;
  }
  return d;
}

// ---------------------------------------------------------------- meshing

/// segment-sequence in Python: the model (path or dict) moved through a 4D sequence (a path:
/// 4D NIfTI, .h5 or DICOM cine folder) by image forces and the chosen internal energy.
py::dict segment_sequence_py(const py::object& model_obj, const fs::path& sequence, const std::string& kind,
                             const py::object& params_obj, int ed_frame, double period_ms) {
  std::string model_source;
  const HeartModel model = model_from(model_obj, model_source);
  SegmentationParams p;
  p.model = parse_segmentation_model(kind, "model_kind");
  json params = json::object();
  if (!params_obj.is_none()) {
    params = py_to_json(params_obj, "params", "");
    segmentation_params_from_json(params, p, "params");
  }
  Sequence4 seq = read_sequence(sequence);
  std::vector<int> source_frames(seq.size());
  for (std::size_t k = 0; k < seq.size(); ++k) source_frames[k] = static_cast<int>(k);
  if (ed_frame != 0 || period_ms != 0) {
    PROHEART_REQUIRE(ed_frame >= 0 && ed_frame < static_cast<int>(seq.size()), sequence.string(), "ed_frame",
                     "frame " << ed_frame << " is outside the sequence's " << seq.size() << " frames (0-based)");
    PROHEART_REQUIRE(period_ms == 0 || (std::isfinite(period_ms) && period_ms > 0), "", "period_ms",
                     "must be > 0 ms, got " << period_ms);
    seq = start_cycle_at(seq, ed_frame, period_ms == 0 ? cine_period_ms(seq.times_ms) : period_ms, &source_frames,
                         sequence.string());
  }
  SegmentationModelInput in;
  in.mesh = &model.mesh;
  in.surfaces = model.surfaces;
  in.fibres = model.fibres;
  in.labels = model.labels;
  in.source = model_source;
  SegmentationResult r;
  {
    py::gil_scoped_release release;
    r = segment_sequence(in, seq.frames, seq.times_ms, p, sequence.string());
  }
  const auto F = static_cast<py::ssize_t>(r.frames.size()), N = static_cast<py::ssize_t>(model.mesh.point_count());
  py::array_t<double> disp({F, N, static_cast<py::ssize_t>(3)});
  std::vector<double> times, lv, rv;
  for (py::ssize_t f = 0; f < F; ++f) {
    const SegmentedFrame& fr = r.frames[static_cast<std::size_t>(f)];
    times.push_back(fr.time_ms);
    lv.push_back(fr.lv_volume_ml);
    rv.push_back(fr.rv_volume_ml);
    for (py::ssize_t i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) disp.mutable_at(f, i, c) = fr.displacement(i, c);
  }
  py::dict out;
  out["times_ms"] = to_numpy(times);
  out["displacement"] = disp;
  out["lv_volume_ml"] = to_numpy(lv);
  out["rv_volume_ml"] = to_numpy(rv);
  out["source_frames"] = to_numpy(source_frames);
  out["summary"] = json_to_py(r.summary);
  return out;
}

py::tuple surface_to_py(const TriMesh& s) { return py::make_tuple(to_numpy(s.V), to_numpy(s.F)); }
TriMesh surface_from_py(const py::handle& vertices, const py::handle& faces) {
  TriMesh s;
  s.V = matrix_from<Points>(vertices, 3, "surface", "vertices");
  s.F = index_matrix_from<Triangles>(faces, 3, "surface", "faces");
  PROHEART_REQUIRE(s.V.allFinite(), "surface", "vertices", "non-finite coordinates");
  for (Eigen::Index i = 0; i < s.F.size(); ++i)
    PROHEART_REQUIRE(s.F.data()[i] >= 0 && s.F.data()[i] < s.V.rows(), "surface", "faces",
                     "refers to vertex " << s.F.data()[i] << ", out of range [0, " << s.V.rows() << ")");
  return s;
}

Mask3 mask_from_py(const py::handle& mask, const py::handle& affine) {
  auto a = py::array_t<std::uint8_t, py::array::f_style | py::array::forcecast>::ensure(mask);
  PROHEART_REQUIRE(a && a.ndim() == 3, "mask", "mask", "expected a 3-D array indexed [i, j, k]");
  ImageGeometry g;
  g.dims = Vec3i(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(2)));
  g.affine = affine_from(affine, py::none());
  Mask3 m(g);
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = a.data()[i] ? 1 : 0;
  return m;
}

TetCriteria criteria(double facet_angle_deg, double facet_size_mm, double facet_distance_mm,
                     double cell_radius_edge_ratio, double cell_size_mm, int seed) {
  TetCriteria c;
  c.facet_angle_deg = facet_angle_deg;
  c.facet_size_mm = facet_size_mm;
  c.facet_distance_mm = facet_distance_mm;
  c.cell_radius_edge_ratio = cell_radius_edge_ratio;
  c.cell_size_mm = cell_size_mm;
  c.seed = seed;
  for (auto [opt, v] : {std::pair{"facet_size_mm", facet_size_mm}, {"facet_distance_mm", facet_distance_mm},
                        {"cell_size_mm", cell_size_mm}})
    PROHEART_REQUIRE(v >= 0, "", opt, "must be >= 0 mm (0: automatic), got " << v);
  check_criteria(c);
  return c;
}

/// The meshing path of mesh-from-image (tools/mesh-from-image.cpp), stage by stage through the
/// same library calls and with the same defaults: select -> closing -> largest 6-connected
/// component -> marching cubes -> Taubin -> decimation -> Mesh_3 -> anatomy.
py::dict mesh_from_image_py(const fs::path& image, const py::object& labels_obj, const py::object& threshold_obj,
                         double closing_mm, bool keep_largest, int smooth, int decimate_faces, double facet_angle_deg,
                         double facet_size_mm, double facet_distance_mm, double cell_radius_edge_ratio,
                         double cell_size_mm, int seed, bool anatomy, bool fibres, const py::object& lv_label,
                         const py::object& rv_label, const py::object& alpha_endo_deg, const py::object& alpha_epi_deg,
                         const py::object& atlas_obj, const py::object& atlas_fibres_obj, const std::string& align,
                         bool label_domain, const std::string& thick_slices, double thick_ratio,
                         double slice_spacing_mm) {
  const std::string in = image.string();
  const bool by_labels = !labels_obj.is_none(), by_range = !threshold_obj.is_none();
  PROHEART_REQUIRE(by_labels != by_range, in, "labels/threshold",
                   "give the myocardium as labels=[L, ...] or threshold=(LO, HI), one of them");
  PROHEART_REQUIRE(closing_mm >= 0, in, "closing_mm", "must be >= 0 mm, got " << closing_mm);
  PROHEART_REQUIRE(smooth >= 0, in, "smooth", "must be >= 0, got " << smooth);
  PROHEART_REQUIRE(decimate_faces >= 0, in, "decimate_faces", "must be >= 0, got " << decimate_faces);
  for (auto [opt, v] : {std::pair{"facet_size_mm", facet_size_mm}, {"facet_distance_mm", facet_distance_mm},
                        {"cell_size_mm", cell_size_mm}})
    PROHEART_REQUIRE(v > 0, in, opt, "must be > 0 mm, got " << v);
  const TetCriteria c = criteria(facet_angle_deg, facet_size_mm, facet_distance_mm, cell_radius_edge_ratio,
                                 cell_size_mm, seed);
  AnatomyParams ap;
  if (!lv_label.is_none()) ap.tags.lv_blood_label = lv_label.cast<int>();
  if (!rv_label.is_none()) ap.tags.rv_blood_label = rv_label.cast<int>();
  if (!alpha_endo_deg.is_none()) ap.ldrb.alpha_endo_deg = alpha_endo_deg.cast<double>();
  if (!alpha_epi_deg.is_none()) ap.ldrb.alpha_epi_deg = alpha_epi_deg.cast<double>();
  for (auto [opt, v] : {std::pair{"alpha_endo_deg", ap.ldrb.alpha_endo_deg}, {"alpha_epi_deg", ap.ldrb.alpha_epi_deg}})
    PROHEART_REQUIRE(std::abs(v) <= 90, in, opt, "must be within [-90, 90] degrees, got " << v);
  const std::string atlas_path = atlas_obj.is_none() ? "" : atlas_obj.cast<fs::path>().string();
  const std::string atlas_fibres_path = atlas_fibres_obj.is_none() ? "" : atlas_fibres_obj.cast<fs::path>().string();
  AtlasInput atlas;
  atlas.align.method = parse_align_method(align, "align");
  PROHEART_REQUIRE(anatomy || (atlas_path.empty() && atlas_fibres_path.empty()), in, "anatomy",
                   "atlas and atlas_fibres need the anatomy stage");
  PROHEART_REQUIRE(fibres || atlas_fibres_path.empty(), in, "fibres", "atlas_fibres needs the fibres");
  std::vector<int> labels;
  std::vector<double> range;
  if (by_labels) labels = labels_obj.cast<std::vector<int>>();
  if (by_range) {
    range = threshold_obj.cast<std::vector<double>>();
    PROHEART_REQUIRE(range.size() == 2, in, "threshold", "expected (LO, HI), got " << range.size() << " values");
    PROHEART_REQUIRE(range[0] <= range[1], in, "threshold", "LO must be <= HI, got " << range[0] << " " << range[1]);
  }
  json options = {{"image", in},
                  {"closing_mm", closing_mm},
                  {"keep_largest", keep_largest},
                  {"smooth", smooth},
                  {"decimate_faces", decimate_faces},
                  {"facet_angle_deg", c.facet_angle_deg},
                  {"facet_size_mm", c.facet_size_mm},
                  {"facet_distance_mm", c.facet_distance_mm},
                  {"cell_radius_edge_ratio", c.cell_radius_edge_ratio},
                  {"cell_size_mm", c.cell_size_mm},
                  {"perturb", c.perturb},
                  {"exude", c.exude},
                  {"seed", c.seed},
                  {"domain", label_domain ? "labelled image" : "polyhedral (decimated surface)"},
                  {"anatomy", anatomy},
                  {"fibres", fibres},
                  {"lv_label", ap.tags.lv_blood_label},
                  {"rv_label", ap.tags.rv_blood_label},
                  {"alpha_endo_deg", ap.ldrb.alpha_endo_deg},
                  {"alpha_epi_deg", ap.ldrb.alpha_epi_deg},
                  {"atlas", atlas_path},
                  {"atlas_fibres", atlas_fibres_path},
                  {"align", align},
                  {"thick_slices", thick_slices},
                  {"thick_ratio", thick_ratio},
                  {"slice_spacing_mm", slice_spacing_mm}};
  if (by_range) options["threshold"] = range;
  if (by_labels) options["labels"] = labels;
  MeshFromImageParams mp;
  mp.thick_slices = parse_thick_slice_mode(thick_slices, "thick_slices");
  PROHEART_REQUIRE(thick_ratio > 0, in, "thick_ratio", "must be > 0, got " << thick_ratio);
  PROHEART_REQUIRE(std::isfinite(slice_spacing_mm) && slice_spacing_mm >= 0, in, "slice_spacing_mm",
                   "must be >= 0 mm (0 = the in-plane spacing), got " << slice_spacing_mm);
  mp.threshold = by_range;
  if (by_range) mp.lo = range[0], mp.hi = range[1];
  mp.labels = labels;
  mp.closing_mm = closing_mm;
  mp.keep_largest = keep_largest;
  mp.smooth = smooth;
  mp.decimate_faces = decimate_faces;
  mp.label_domain = label_domain;
  mp.criteria = c;
  mp.thick_ratio = thick_ratio;
  mp.interpolation.slice_spacing_mm = slice_spacing_mm;
  if (by_labels && anatomy && !labels.empty()) {
    mp.interpolation.cavity_label = ap.tags.lv_blood_label;
    mp.interpolation.wall_label = labels.front();
  }
  mp.source = in;

  HeartModel model;
  json quality;
  TriMesh surface;
  {
    py::gil_scoped_release release;
    Labels3 zones;
    VectorImage3 atlas_vectors;
    if (!atlas_path.empty()) {
      zones = read_image<std::int32_t>(atlas_path);
      atlas.zones = &zones;
      atlas.zones_source = atlas_path;
    }
    if (!atlas_fibres_path.empty()) {
      atlas_vectors = read_vector_image(atlas_fibres_path);
      atlas.vectors = &atlas_vectors;
      atlas.vectors_source = atlas_fibres_path;
    }
    Labels3 L0;
    Image3<float> intensity;
    if (by_range)
      intensity = read_image<float>(in);
    else
      L0 = read_image<std::int32_t>(in);
    const MeshFromImageResult mr = proheart::mesh_from_image(L0, intensity, mp);
    const Labels3& L = mr.labels;  // the label image the mesh came from (interpolated thick slices)
    if (mr.interpolated) use_short_axis_base(mr.interpolation, ap);
    const TetMesh& mesh = mr.mesh;
    model.mesh = mesh;
    if (anatomy) {
      ap.fibres = fibres;
      const Anatomy an = build_anatomy(mesh, by_labels ? &L : nullptr, ap, atlas);
      model.surfaces = an.surfaces;
      model.aha = an.aha;
      if (!an.zones.empty()) model.labels = an.zones;
      model.fibres = an.fibres.fibres;
      model.sheets = an.fibres.sheets;
      model.metadata["anatomy"] = an.summary;
    } else {
      model.surfaces["boundary"] = boundary_faces(mesh);
    }
    quality = mr.to_json();
    surface = mr.surface;
    model.metadata["source_image"] = in;
    model.metadata["tool"] = "proheart.mesh_from_image (Python)";
    model.metadata["parameters"] = options;
    model.metadata["meshing"] = quality;
  }
  return model_to_dict(model);
}

/// The anatomy stage on a mesh (what mesh-from-image does after the tets, label-mesh and
/// map-fibres on a model): surface tags from a label image (or geometry), LV axes, AHA segments,
/// atlas zones, fibres. Returns a model dict of the mesh with them.
py::dict build_anatomy_py(const py::object& mesh_obj, const py::object& labels_image, bool fibres,
                          const py::object& lv_label, const py::object& rv_label, const py::object& alpha_endo_deg,
                          const py::object& alpha_epi_deg, const py::object& atlas_obj,
                          const py::object& atlas_fibres_obj, const std::string& align) {
  std::string source;
  HeartModel model = model_from(mesh_obj, source);
  AnatomyParams ap;
  if (!lv_label.is_none()) ap.tags.lv_blood_label = lv_label.cast<int>();
  if (!rv_label.is_none()) ap.tags.rv_blood_label = rv_label.cast<int>();
  if (!alpha_endo_deg.is_none()) ap.ldrb.alpha_endo_deg = alpha_endo_deg.cast<double>();
  if (!alpha_epi_deg.is_none()) ap.ldrb.alpha_epi_deg = alpha_epi_deg.cast<double>();
  for (auto [opt, v] : {std::pair{"alpha_endo_deg", ap.ldrb.alpha_endo_deg}, {"alpha_epi_deg", ap.ldrb.alpha_epi_deg}})
    PROHEART_REQUIRE(std::abs(v) <= 90, source, opt, "must be within [-90, 90] degrees, got " << v);
  ap.fibres = fibres;
  const std::string labels_path = labels_image.is_none() ? "" : labels_image.cast<fs::path>().string();
  const std::string atlas_path = atlas_obj.is_none() ? "" : atlas_obj.cast<fs::path>().string();
  const std::string atlas_fibres_path = atlas_fibres_obj.is_none() ? "" : atlas_fibres_obj.cast<fs::path>().string();
  PROHEART_REQUIRE(fibres || atlas_fibres_path.empty(), source, "fibres", "atlas_fibres needs the fibres");
  AtlasInput atlas;
  atlas.align.method = parse_align_method(align, "align");
  {
    py::gil_scoped_release release;
    Labels3 L, zones;
    VectorImage3 vectors;
    if (!labels_path.empty()) L = read_image<std::int32_t>(labels_path);
    if (!atlas_path.empty()) {
      zones = read_image<std::int32_t>(atlas_path);
      atlas.zones = &zones;
      atlas.zones_source = atlas_path;
    }
    if (!atlas_fibres_path.empty()) {
      vectors = read_vector_image(atlas_fibres_path);
      atlas.vectors = &vectors;
      atlas.vectors_source = atlas_fibres_path;
    }
    const Anatomy an = build_anatomy(model.mesh, labels_path.empty() ? nullptr : &L, ap, atlas);
    model.surfaces = an.surfaces;
    model.aha = an.aha;
    model.labels = an.zones;
    model.fibres = an.fibres.fibres;
    model.sheets = an.fibres.sheets;
    model.metadata["anatomy"] = an.summary;
  }
  return model_to_dict(model);
}

LogLevel parse_log_level(const std::string& s) {
  if (s == "debug") return LogLevel::debug;
  if (s == "info") return LogLevel::info;
  if (s == "warn" || s == "warning") return LogLevel::warn;
  if (s == "error") return LogLevel::error;
  if (s == "quiet") return LogLevel::quiet;
  throw InputError("", "level", "expected debug, info, warn, error or quiet, got '" + s + "'");
}

}  // namespace

PYBIND11_MODULE(proheart, m) {
  m.doc() = "proheart: cardiac image analysis and simulation (the C++ library, numpy in and out)";
  m.attr("__version__") = version();
  set_log_level(LogLevel::warn);  // a library in an interpreter: warnings and errors only (set_log_level)

  // Errors: InputError is a ValueError carrying .file and .field (empty strings when unknown).
  py::dict input_attrs;
  input_attrs["file"] = "";
  input_attrs["field"] = "";
  g_input_error = PyErr_NewExceptionWithDoc(
      "proheart.InputError",
      "A wrong input (file, field, scene key or parameter): .file names the file or source, .field "
      "the header field, dataset, key path or parameter.",
      PyExc_ValueError, input_attrs.ptr());
  g_numerical_error = PyErr_NewExceptionWithDoc(
      "proheart.NumericalError", "A numerical failure the user can act on (smaller step, other parameters).",
      PyExc_RuntimeError, nullptr);
  m.add_object("InputError", py::handle(g_input_error));
  m.add_object("NumericalError", py::handle(g_numerical_error));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object inst = py::reinterpret_steal<py::object>(PyObject_CallOneArg(g_input_error, utf8(e.what()).ptr()));
      if (!inst) return;  // the call set an error
      inst.attr("file") = utf8(e.file());
      inst.attr("field") = utf8(e.field());
      PyErr_SetObject(g_input_error, inst.ptr());
    } catch (const NumericalError& e) {
      PyErr_SetObject(g_numerical_error, utf8(e.what()).ptr());
    }
  });

  m.def("set_log_level", [](const std::string& level) { set_log_level(parse_log_level(level)); }, py::arg("level"),
        "Library messages on stderr: debug, info, warn (the default), error or quiet.");

  // Images.
  m.def(
      "read_image",
      [](const fs::path& path, const std::string& dtype) -> py::tuple {
        if (dtype == "float32") return image_to_py(read_image<float>(path));
        if (dtype == "float64") return image_to_py(read_image<double>(path));
        if (dtype == "int32") return image_to_py(read_image<std::int32_t>(path));
        if (dtype == "int16") return image_to_py(read_image<std::int16_t>(path));
        if (dtype == "uint16") return image_to_py(read_image<std::uint16_t>(path));
        if (dtype == "uint8") return image_to_py(read_image<std::uint8_t>(path));
        throw InputError(path.string(), "dtype", "expected float32, float64, int32, int16, uint16 or uint8, got " + dtype);
      },
      py::arg("path"), py::arg("dtype") = "float32",
      "Reads a 3D image (.nii, .nii.gz, .mhd, .mha, .h5) -> (array, spacing, affine).\n"
      "array[i, j, k] is voxel (i, j, k): x, y, z index order, x fastest in memory (Fortran order), as\n"
      "nibabel's get_fdata() indexes it; spacing (3,) in mm; affine (4, 4) index -> world (NIfTI RAS, mm).");
  m.def(
      "write_image",
      [](const fs::path& path, const py::array& array, const py::object& affine, const py::object& spacing,
         bool nifti2) {
        const Mat4 A = affine_from(affine, spacing);
        const auto dt = array.dtype();
        const char kind = dt.kind();
        const auto size = dt.itemsize();
        if (kind == 'b' || (kind == 'u' && size == 1)) write_image_as<std::uint8_t>(path, array, A, nifti2);
        else if (kind == 'i' && size == 2) write_image_as<std::int16_t>(path, array, A, nifti2);
        else if (kind == 'u' && size == 2) write_image_as<std::uint16_t>(path, array, A, nifti2);
        else if (kind == 'i' && size == 4) write_image_as<std::int32_t>(path, array, A, nifti2);
        else if (kind == 'f' && size == 4) write_image_as<float>(path, array, A, nifti2);
        else if (kind == 'f' && size == 8) write_image_as<double>(path, array, A, nifti2);
        else
          throw InputError(path.string(), "dtype",
                           "voxel type " + py::repr(py::handle(dt)).cast<std::string>() +
                               " is not written: use uint8, int16, uint16, int32, float32 or float64");
      },
      py::arg("path"), py::arg("array"), py::arg("affine") = py::none(), py::arg("spacing") = py::none(),
      py::arg("nifti2") = false,
      "Writes a 3D array indexed [i, j, k] (format from the extension: .nii, .nii.gz, .mhd, .mha, .h5;\n"
      "voxel type from the array's dtype) with its 4x4 affine (or a diagonal one from spacing, mm).");

  // Heart models and series.
  m.def(
      "read_heart_model", [](const fs::path& path) { return model_to_dict(read_heart_model(path)); }, py::arg("path"),
      "Reads a heart model (.h5 or .xdmf) -> dict: points (N, 3) mm, tets (M, 4) int32, labels (M,),\n"
      "aha (M,), fibres (M, 3), sheets (M, 3) (empty when absent), surfaces {name: (F, 3)}, metadata dict.");
  m.def(
      "write_heart_model",
      [](const py::dict& model, const fs::path& path, int gzip_level) {
        HeartModel hm = model_from_dict(model, "model");
        HeartModelWriteOptions o;
        o.gzip_level = gzip_level;
        write_heart_model(hm, path, o);
      },
      py::arg("model"), py::arg("path"), py::arg("gzip_level") = 0,
      "Writes a model dict (as read_heart_model returns) to path (.h5) and its .xdmf, atomically.");
  m.def(
      "read_time_series", [](const fs::path& path) { return series_to_dict(read_time_series(path)); },
      py::arg("path"),
      "Reads a time series (.h5 from simulate-heart, make-phantom --motion-of, ...) -> dict: points,\n"
      "tets, times_ms (S,), displacement (S, N, 3) or None, point_fields {name: (S, N)}, cell_fields\n"
      "{name: (S, M)}, static {name: (N,)}, metadata.");

  // Meshing.
  m.def("mesh_from_image", &mesh_from_image_py, py::arg("image"), py::kw_only(), py::arg("labels") = py::none(),
        py::arg("threshold") = py::none(), py::arg("closing_mm") = 0.0, py::arg("keep_largest") = true,
        py::arg("smooth") = 0, py::arg("decimate_faces") = 8000, py::arg("facet_angle_deg") = 25.0,
        py::arg("facet_size_mm") = 3.0, py::arg("facet_distance_mm") = 0.5, py::arg("cell_radius_edge_ratio") = 3.0,
        py::arg("cell_size_mm") = 3.0, py::arg("seed") = 0, py::arg("anatomy") = true, py::arg("fibres") = true,
        py::arg("lv_label") = py::none(), py::arg("rv_label") = py::none(), py::arg("alpha_endo_deg") = py::none(),
        py::arg("alpha_epi_deg") = py::none(), py::arg("atlas") = py::none(), py::arg("atlas_fibres") = py::none(),
        py::arg("align") = "rigid+scale", py::arg("label_domain") = false, py::arg("thick_slices") = "auto",
        py::arg("thick_ratio") = 2.0, py::arg("slice_spacing_mm") = 0.0,
        "The meshing path of mesh-from-image (tetmesh/mesh_from_image.h), same stages, options and defaults:\n"
        "image -> [thick slices: shape-based interpolation, thick_slices='auto'|'on'|'off'] -> mask (labels=[...]\n"
        "or threshold=(lo, hi)) -> closing -> largest 6-connected component -> marching cubes -> Taubin ->\n"
        "decimation -> CGAL Mesh_3 -> anatomy (surface tags, AHA, atlas zones, fibres). Returns a model dict\n"
        "(write it with write_heart_model); metadata['meshing'] holds quality.json's measures.");
  m.def("build_anatomy", &build_anatomy_py, py::arg("model"), py::kw_only(), py::arg("labels_image") = py::none(),
        py::arg("fibres") = true, py::arg("lv_label") = py::none(), py::arg("rv_label") = py::none(),
        py::arg("alpha_endo_deg") = py::none(), py::arg("alpha_epi_deg") = py::none(), py::arg("atlas") = py::none(),
        py::arg("atlas_fibres") = py::none(), py::arg("align") = "rigid+scale",
        "The anatomy stage (lib/anatomy) on a model (path or dict; only points and tets are used):\n"
        "surfaces lv_endo/rv_endo/epi/base tagged from labels_image's cavity labels (lv_label 2, rv_label 3)\n"
        "or from geometry, LV axes, AHA segments, atlas zones (atlas=zone image) and fibres (LDRB, or\n"
        "atlas_fibres=vector image). Returns the model dict with them; metadata['anatomy'] says what was done.");
  m.def(
      "marching_cubes",
      [](const py::array& mask, const py::object& affine) { return surface_to_py(marching_cubes(mask_from_py(mask, affine))); },
      py::arg("mask"), py::arg("affine") = py::none(),
      "Closed, manifold marching-cubes surface of a mask [i, j, k] (nonzero inside) in world mm -> (vertices, faces).");
  m.def(
      "decimate",
      [](const py::array& vertices, const py::array& faces, int target_faces) {
        DecimateParams p;
        p.target_faces = target_faces;
        PROHEART_REQUIRE(target_faces > 0, "", "target_faces", "must be > 0, got " << target_faces);
        DecimateResult r;
        TriMesh s = surface_from_py(vertices, faces);
        {
          py::gil_scoped_release release;
          r = decimate(s, p);
        }
        return py::make_tuple(to_numpy(r.mesh.V), to_numpy(r.mesh.F), r.hausdorff_mm);
      },
      py::arg("vertices"), py::arg("faces"), py::arg("target_faces"),
      "CGAL edge-collapse decimation (Garland-Heckbert) -> (vertices, faces, hausdorff_mm).");
  m.def(
      "tetrahedralize",
      [](const py::array& vertices, const py::array& faces, double facet_angle_deg, double facet_size_mm,
         double facet_distance_mm, double cell_radius_edge_ratio, double cell_size_mm, int seed) {
        const TetCriteria c = criteria(facet_angle_deg, facet_size_mm, facet_distance_mm, cell_radius_edge_ratio,
                                       cell_size_mm, seed);
        TriMesh s = surface_from_py(vertices, faces);
        TetMesh t;
        {
          py::gil_scoped_release release;
          t = tetrahedralize_surface(s, c);
        }
        return py::make_tuple(to_numpy(t.points), to_numpy(t.tets));
      },
      py::arg("vertices"), py::arg("faces"), py::kw_only(), py::arg("facet_angle_deg") = 25.0,
      py::arg("facet_size_mm") = 0.0, py::arg("facet_distance_mm") = 0.0, py::arg("cell_radius_edge_ratio") = 3.0,
      py::arg("cell_size_mm") = 0.0, py::arg("seed") = 0,
      "CGAL Mesh_3 tetrahedra inside a closed surface (inner closed components are holes) -> (points, tets).\n"
      "Sizes 0 are automatic (tetra-from-surface's defaults).");
  m.def(
      "tet_quality",
      [](const py::array& points, const py::array& tets) {
        TetMesh t;
        t.points = matrix_from<Points>(points, 3, "mesh", "points");
        t.tets = index_matrix_from<Tetrahedra>(tets, 4, "mesh", "tets");
        check_read_tets(t, "mesh", "tets");
        return json_to_py(to_json(tet_quality(t)));
      },
      py::arg("points"), py::arg("tets"), "Quality measures of a tet mesh (dihedral angles, volumes, radius-edge).");

  // Simulation and analysis.
  m.def("simulate", &simulate, py::arg("model"), py::arg("scene"), py::kw_only(), py::arg("scene_source") = "scene",
        py::arg("frames") = true,
        "Runs a scene on a heart model (a path or a dict), as simulate-heart does (lib/ep/scene.h,\n"
        "lib/mechanics/scene.h). Returns a dict: activation_time_ms, repolarisation_time_ms, apd_ms (N,),\n"
        "-1 where the event did not happen; summary (summary.json's content); u (F, N) float32 and\n"
        "u_times_ms for Aliev-Panfilov; with mechanics: beat (the per-step record: times_ms,\n"
        "lv/rv_volume_mL, pressure_mmHg, arterial_mmHg, phases, lv_ef_percent, rv_ef_percent), times_ms,\n"
        "displacement (F, N, 3) mm and sigma_c_kPa (F, M) of the saved frames. scene_source names the\n"
        "scene in errors (InputError.file); frames=False keeps only maps and records.");
  m.def("segment_sequence", &segment_sequence_py, py::arg("model"), py::arg("sequence"), py::kw_only(),
        py::arg("model_kind") = "proactive", py::arg("params") = py::none(), py::arg("ed_frame") = 0,
        py::arg("period_ms") = 0.0,
        "Segments a 4D sequence (a 4D NIfTI, .h5 or DICOM cine folder) with a heart model placed at its ED\n"
        "frame, as segment-sequence does (lib/segmentation/segment.h): model_kind passive | proactive |\n"
        "model-only, params the --params JSON as a dict, ed_frame/period_ms turn the cycle to start at\n"
        "its ED. Returns a dict: times_ms (F,), displacement (F, N, 3) mm from the model's points,\n"
        "lv_volume_ml, rv_volume_ml (F,), source_frames (F,), summary (summary.json's segmentation part).\n"
        "The displacements are analyse_motion's input.");
  m.def("analyse_motion", &analyse_motion_py, py::arg("model"), py::arg("times_ms"), py::arg("displacements"),
        py::kw_only(), py::arg("level_bounds") = std::pair<double, double>{1.0 / 3.0, 2.0 / 3.0},
        py::arg("twist_surface") = "epi", py::arg("radial_surface") = "lv_endo",
        py::arg("min_radius_fraction") = 0.05, py::arg("strain") = true, py::arg("thickness") = true,
        "Cardiac function of a moving model (lib/analysis/motion_analysis.h, heart-report's analysis):\n"
        "times_ms (S,), displacements (S, N, 3) mm from the model's points. Returns heart-report's\n"
        "report.json content (numeric lists as arrays) plus lv_ef_percent, lv_edv_ml, lv_esv_ml,\n"
        "lv_volume_ml (S,), rv_volume_ml, rv_ef_percent, twist_deg (S,), peak_twist_deg at the top level.");
}
