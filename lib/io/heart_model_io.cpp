#include "io/heart_model_io.h"

#include <cmath>
#include <fstream>

#include "core/atomic_file.h"
#include "core/bounds.h"
#include "core/error.h"
#include "core/hdf5.h"
#include "core/log.h"
#include "core/output_set.h"
#include "io/xdmf.h"
#include "tetmesh/vtu_io.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "proheart-heart-model";
constexpr int kVersion = 1;

void check_directions(const Points& d, Eigen::Index m, const std::string& file, const std::string& field) {
  if (d.rows() == 0) return;
  PROHEART_REQUIRE(d.rows() == m, file, field, "expected " << m << " rows (one per tet), got " << d.rows());
  for (Eigen::Index t = 0; t < m; ++t) {
    const double n = d.row(t).norm();
    PROHEART_REQUIRE(std::isfinite(n) && (n == 0 || std::abs(n - 1) < 1e-3), file, field,
                     "tet " << t << ": expected a unit vector or zero, got length " << n);
  }
}

void check_per_tet(const std::vector<int>& v, Eigen::Index m, const std::string& file, const std::string& field) {
  PROHEART_REQUIRE(v.empty() || static_cast<Eigen::Index>(v.size()) == m, file, field,
                   "expected " << m << " values (one per tet), got " << v.size());
}

// Everything read_heart_model checks, for writer and reader alike (mutable: reading may
// not reorient, so nothing changes).
void validate(HeartModel& model, const std::string& file) {
  const Eigen::Index m = model.mesh.tets.rows();
  PROHEART_REQUIRE(model.mesh.points.rows() > 0, file, "/mesh/points", "no points");
  PROHEART_REQUIRE(m > 0, file, "/mesh/tets", "no tetrahedra");
  check_read_tets(model.mesh, file, "/mesh/tets");
  check_per_tet(model.labels, m, file, "/cells/labels");
  check_per_tet(model.aha, m, file, "/cells/aha");
  for (std::size_t t = 0; t < model.aha.size(); ++t)
    PROHEART_REQUIRE(model.aha[t] >= 0 && model.aha[t] <= 17, file, "/cells/aha",
                     "tet " << t << ": AHA segment " << model.aha[t] << ", expected 0..17");
  check_directions(model.fibres, m, file, "/cells/fibres");
  check_directions(model.sheets, m, file, "/cells/sheets");
  for (const auto& [name, tris] : model.surfaces) {
    const std::string field = "/surfaces/" + name;
    PROHEART_REQUIRE(!name.empty() && name.find('/') == std::string::npos, file, field, "bad surface name");
    for (Eigen::Index f = 0; f < tris.rows(); ++f)
      for (int k = 0; k < 3; ++k)
        PROHEART_REQUIRE(tris(f, k) >= 0 && tris(f, k) < model.mesh.points.rows(), file, field,
                         "triangle " << f << " refers to point " << tris(f, k) << ", out of range [0, "
                                     << model.mesh.points.rows() << ")");
  }
}

}  // namespace

void write_heart_model(const HeartModel& model_in, const fs::path& h5path, const HeartModelWriteOptions& opts) {
  const std::string file = h5path.string();
  HeartModel model = model_in;  // validate() takes a mutable model; no reorientation happens
  validate(model, file);
  nlohmann::json meta = model.metadata.is_object() ? model.metadata : nlohmann::json::object();
  meta["proheart_version"] = version();
  if (!meta.contains("units")) meta["units"] = {{"length", "mm"}};

  const fs::path xdmf = xdmf_path_for(h5path);
  const std::string h5name = h5path.filename().string();
  const h5::WriteOptions w{opts.gzip_level, {}};
  AtomicFile out(h5path);
  XdmfGrid grid;
  grid.name = "heart";
  {
    h5::File f = h5::File::create(out.temp_path(), h5path);
    f.write_attribute("/", "format", std::string(kFormat));
    f.write_attribute("/", "format_version", kVersion);
    f.write_attribute("/", "metadata", meta.dump());
    f.write_matrix("/mesh/points", model.mesh.points, w);
    f.write_attribute("/mesh/points", "units", std::string("mm"));
    f.write_matrix("/mesh/tets", model.mesh.tets, w);
    grid.points = xdmf_item(f, h5name, "/mesh/points");
    grid.cells = xdmf_item(f, h5name, "/mesh/tets");
    auto ints = [&](const std::vector<int>& v, const std::string& name) {
      if (v.empty()) return;
      f.write("/cells/" + name, v.data(), {static_cast<std::uint64_t>(v.size())}, w);
      grid.attributes.push_back({name, "Cell", "Scalar", xdmf_item(f, h5name, "/cells/" + name)});
    };
    auto vecs = [&](const Points& p, const std::string& name) {
      if (p.rows() == 0) return;
      f.write_matrix("/cells/" + name, p, w);
      grid.attributes.push_back({name, "Cell", "Vector", xdmf_item(f, h5name, "/cells/" + name)});
    };
    ints(model.labels, "labels");
    ints(model.aha, "aha");
    vecs(model.fibres, "fibres");
    vecs(model.sheets, "sheets");
    f.create_group("/surfaces");
    for (const auto& [name, tris] : model.surfaces) f.write_matrix("/surfaces/" + name, tris, w);
    f.close();
  }
  AtomicFile xout(xdmf);
  {
    std::ofstream x(xout.temp_path(), std::ios::binary);
    x << xdmf_document({grid}, false);
    x.close();
    if (!x) throw InputError(xdmf.string(), "output", "cannot write the file");
  }
  // The XDMF describes its HDF5 file (dimensions): the old one goes first, so a kill between the
  // two renames leaves the new .h5 without an .xdmf, never beside the old run's.
  std::error_code ec;
  fs::remove(xdmf, ec);
  out.commit();
  xout.commit();
}

namespace {

HeartModel read_heart_model_h5(const fs::path& h5path) {
  const std::string file = h5path.string();
  h5::File f = h5::File::open(h5path);
  PROHEART_REQUIRE(f.has_attribute("/", "format"), file, "/@format",
                   "missing: not a proheart heart model (expected format \"" << kFormat << "\")");
  const std::string format = f.read_string_attribute("/", "format");
  PROHEART_REQUIRE(format == kFormat, file, "/@format", "expected \"" << kFormat << "\", got \"" << format << "\"");
  const std::int64_t ver = f.read_int_attribute("/", "format_version");
  PROHEART_REQUIRE(ver >= 1 && ver <= kVersion, file, "/@format_version",
                   "version " << ver << " is not supported (this proheart reads 1.." << kVersion << ")");

  HeartModel model;
  model.mesh.points = f.read_matrix<double, 3>("/mesh/points");
  model.mesh.tets = f.read_matrix<int, 4>("/mesh/tets");
  const auto m = static_cast<std::uint64_t>(model.mesh.tets.rows());
  if (f.exists("/cells/labels")) model.labels = f.read_vector<int>("/cells/labels", m);
  if (f.exists("/cells/aha")) model.aha = f.read_vector<int>("/cells/aha", m);
  if (f.exists("/cells/fibres")) model.fibres = f.read_matrix<double, 3>("/cells/fibres", static_cast<Eigen::Index>(m));
  if (f.exists("/cells/sheets")) model.sheets = f.read_matrix<double, 3>("/cells/sheets", static_cast<Eigen::Index>(m));
  if (f.is_group("/surfaces"))
    for (const auto& name : f.members("/surfaces")) model.surfaces[name] = f.read_matrix<int, 3>("/surfaces/" + name);
  if (f.has_attribute("/", "metadata")) {
    const std::string text = f.read_string_attribute("/", "metadata");
    try {
      model.metadata = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(file, "/@metadata", std::string("invalid JSON: ") + e.what());
    }
  }
  for (Eigen::Index i = 0; i < model.mesh.points.rows(); ++i)
    PROHEART_REQUIRE(model.mesh.points.row(i).allFinite(), file, "/mesh/points", "point " << i << " is not finite");
  require_plausible_points(model.mesh.points, file, "/mesh/points");
  validate(model, file);
  return model;
}

}  // namespace

HeartModel read_heart_model(const fs::path& path) {
  const fs::path h5path = hdf5_path_for(path);
  // libhdf5 can crash or loop on a damaged file: the same read runs in a checking child first.
  h5::check_in_child(h5path, [&] { (void)read_heart_model_h5(h5path); });
  HeartModel model = read_heart_model_h5(h5path);
  warn_if_not_in_its_set(h5path);  // a model of another run than the files beside it (core/output_set.h)
  return model;
}

}  // namespace proheart
