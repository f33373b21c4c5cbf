#include "io/time_series.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>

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

constexpr const char* kFormat = "proheart-time-series";
constexpr int kVersion = 1;

std::string step_group(std::size_t k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "/steps/%06zu", k);
  return buf;
}

bool valid_name(const std::string& n) {
  return !n.empty() && n.find('/') == std::string::npos && n != "cell" && n != "displacement";
}

template <class M>
void require_finite(const M& m, const std::string& file, std::size_t step, double t, const std::string& field) {
  for (Eigen::Index i = 0; i < m.size(); ++i)
    if (!std::isfinite(m.data()[i])) {
      std::ostringstream os;
      os << file << ": step " << step << " (t = " << t << " ms): " << field << " has a non-finite value at entry " << i;
      throw NumericalError(os.str());
    }
}

}  // namespace

// ---- writer ------------------------------------------------------------------------------

struct TimeSeriesWriter::Impl {
  fs::path h5path, xdmfpath;
  std::string file, h5name;
  AtomicFile h5out, xout;
  h5::File f;
  Eigen::Index n = 0, m = 0;
  std::vector<double> times;
  std::optional<bool> has_disp;
  std::set<std::string> pnames, cnames, statics;
  nlohmann::json metadata;
  h5::WriteOptions w;
  bool closed = false;

  Impl(const fs::path& p, const TetMesh& mesh, const nlohmann::json& meta, const TimeSeriesWriteOptions& o)
      : h5path(p),
        xdmfpath(xdmf_path_for(p)),
        file(p.string()),
        h5name(p.filename().string()),
        h5out(p),
        xout(xdmf_path_for(p)),
        f(h5::File::create(h5out.temp_path(), p)),
        n(mesh.points.rows()),
        m(mesh.tets.rows()),
        metadata(meta.is_object() ? meta : nlohmann::json::object()),
        w{o.gzip_level, {}} {
    PROHEART_REQUIRE(n > 0 && m > 0, file, "/mesh", "the series needs a mesh with points and tets");
    f.write_attribute("/", "format", std::string(kFormat));
    f.write_attribute("/", "format_version", kVersion);
    f.write_matrix("/mesh/points", mesh.points, w);
    f.write_attribute("/mesh/points", "units", std::string("mm"));
    f.write_matrix("/mesh/tets", mesh.tets, w);
    f.create_group("/steps");
    f.create_group("/static");
  }
};

TimeSeriesWriter::TimeSeriesWriter(const fs::path& h5, const TetMesh& mesh, const nlohmann::json& metadata,
                                   const TimeSeriesWriteOptions& opts)
    : impl_(std::make_unique<Impl>(h5, mesh, metadata, opts)) {}

TimeSeriesWriter::~TimeSeriesWriter() = default;  // AtomicFile removes the temporaries if not closed

std::size_t TimeSeriesWriter::step_count() const { return impl_->times.size(); }

void TimeSeriesWriter::set_static_field(const std::string& name, const Eigen::VectorXd& values) {
  Impl& s = *impl_;
  PROHEART_REQUIRE(!s.closed, s.file, "/static/" + name, "internal: the series is closed");
  PROHEART_REQUIRE(valid_name(name), s.file, "/static/" + name, "bad field name");
  PROHEART_REQUIRE(values.size() == s.n, s.file, "/static/" + name,
                   "expected " << s.n << " values (one per point), got " << values.size());
  require_finite(values, s.file, 0, 0.0, "static field " + name);
  std::vector<double> v(values.data(), values.data() + values.size());
  s.f.write("/static/" + name, v, {static_cast<std::uint64_t>(v.size())}, s.w);
  s.statics.insert(name);
}

void TimeSeriesWriter::set_metadata(const std::string& key, const nlohmann::json& value) {
  impl_->metadata[key] = value;
}

void TimeSeriesWriter::append(const TimeStep& st) {
  Impl& s = *impl_;
  const std::size_t k = s.times.size();
  const std::string g = step_group(k);
  PROHEART_REQUIRE(!s.closed, s.file, g, "internal: the series is closed");
  PROHEART_REQUIRE(std::isfinite(st.time_ms), s.file, g, "time is not finite");
  PROHEART_REQUIRE(s.times.empty() || st.time_ms > s.times.back(), s.file, g,
                   "times must increase: " << st.time_ms << " ms after " << s.times.back() << " ms");
  const bool disp = st.displacement.rows() > 0;
  std::set<std::string> pn, cn;
  for (const auto& [name, v] : st.point_fields) pn.insert(name);
  for (const auto& [name, v] : st.cell_fields) cn.insert(name);
  if (!s.has_disp) {
    s.has_disp = disp;
    s.pnames = pn;
    s.cnames = cn;
    for (const auto& name : pn) PROHEART_REQUIRE(valid_name(name), s.file, g + "/" + name, "bad field name");
    for (const auto& name : cn) PROHEART_REQUIRE(valid_name(name), s.file, g + "/cell/" + name, "bad field name");
  }
  PROHEART_REQUIRE(disp == *s.has_disp, s.file, g + "/displacement",
                   (disp ? "present" : "missing") << " but the first step " << (disp ? "had none" : "had it"));
  PROHEART_REQUIRE(pn == s.pnames && cn == s.cnames, s.file, g, "the fields differ from those of the first step");
  if (disp) {
    PROHEART_REQUIRE(st.displacement.rows() == s.n, s.file, g + "/displacement",
                     "expected " << s.n << "×3, got " << st.displacement.rows() << "×3");
    require_finite(st.displacement, s.file, k, st.time_ms, "displacement");
  }
  for (const auto& [name, v] : st.point_fields) {
    PROHEART_REQUIRE(v.size() == s.n, s.file, g + "/" + name, "expected " << s.n << " values (one per point), got " << v.size());
    require_finite(v, s.file, k, st.time_ms, name);
  }
  for (const auto& [name, v] : st.cell_fields) {
    PROHEART_REQUIRE(v.size() == s.m, s.file, g + "/cell/" + name, "expected " << s.m << " values (one per tet), got " << v.size());
    require_finite(v, s.file, k, st.time_ms, name);
  }
  s.f.create_group(g);
  s.f.write_attribute(g, "time_ms", st.time_ms);
  if (disp) s.f.write_matrix(g + "/displacement", st.displacement, s.w);
  for (const auto& [name, v] : st.point_fields)
    s.f.write(g + "/" + name, v.data(), {static_cast<std::uint64_t>(v.size())}, s.w);
  for (const auto& [name, v] : st.cell_fields)
    s.f.write(g + "/cell/" + name, v.data(), {static_cast<std::uint64_t>(v.size())}, s.w);
  s.times.push_back(st.time_ms);
  if (k % 16 == 15) s.f.flush();
}

void TimeSeriesWriter::close() {
  Impl& s = *impl_;
  if (s.closed) return;
  PROHEART_REQUIRE(!s.times.empty(), s.file, "/times_ms", "a series needs at least one step");
  s.f.write("/times_ms", s.times, {static_cast<std::uint64_t>(s.times.size())});
  s.f.write_attribute("/times_ms", "units", std::string("ms"));
  nlohmann::json meta = s.metadata;
  meta["proheart_version"] = version();
  if (!meta.contains("units")) meta["units"] = {{"length", "mm"}, {"time", "ms"}};
  s.f.write_attribute("/", "metadata", meta.dump());

  std::vector<XdmfGrid> grids;
  const XdmfDataItem pts = xdmf_item(s.f, s.h5name, "/mesh/points");
  const XdmfDataItem tets = xdmf_item(s.f, s.h5name, "/mesh/tets");
  std::vector<XdmfAttribute> statics;
  for (const auto& name : s.statics) statics.push_back({name, "Node", "Scalar", xdmf_item(s.f, s.h5name, "/static/" + name)});
  for (std::size_t k = 0; k < s.times.size(); ++k) {
    const std::string g = step_group(k);
    XdmfGrid grid;
    grid.name = "step_" + std::to_string(k);
    grid.points = pts;
    grid.cells = tets;
    grid.time_ms = s.times[k];
    if (*s.has_disp) grid.attributes.push_back({"displacement", "Node", "Vector", xdmf_item(s.f, s.h5name, g + "/displacement")});
    for (const auto& name : s.pnames) grid.attributes.push_back({name, "Node", "Scalar", xdmf_item(s.f, s.h5name, g + "/" + name)});
    for (const auto& name : s.cnames)
      grid.attributes.push_back({name, "Cell", "Scalar", xdmf_item(s.f, s.h5name, g + "/cell/" + name)});
    grid.attributes.insert(grid.attributes.end(), statics.begin(), statics.end());
    grids.push_back(std::move(grid));
  }
  s.f.close();
  {
    std::ofstream x(s.xout.temp_path(), std::ios::binary);
    x << xdmf_document(grids, true);
    x.close();
    if (!x) throw InputError(s.xdmfpath.string(), "output", "cannot write the file");
  }
  // The old XDMF first (it describes the old .h5): a kill between the renames leaves no stale pair.
  std::error_code ec;
  fs::remove(s.xdmfpath, ec);
  s.h5out.commit();
  s.xout.commit();
  s.closed = true;
}

void write_time_series(const TimeSeries& ts, const fs::path& h5, const TimeSeriesWriteOptions& opts) {
  const std::string file = h5.string();
  const std::size_t S = ts.times_ms.size();
  PROHEART_REQUIRE(ts.displacement.empty() || ts.displacement.size() == S, file, "displacement",
                   "expected " << S << " steps, got " << ts.displacement.size());
  for (const auto& [name, v] : ts.point_fields)
    PROHEART_REQUIRE(v.size() == S, file, name, "expected " << S << " steps, got " << v.size());
  for (const auto& [name, v] : ts.cell_fields)
    PROHEART_REQUIRE(v.size() == S, file, name, "expected " << S << " steps, got " << v.size());
  TimeSeriesWriter w(h5, ts.mesh, ts.metadata, opts);
  for (const auto& [name, v] : ts.static_point_fields) w.set_static_field(name, v);
  for (std::size_t k = 0; k < S; ++k) {
    TimeStep st;
    st.time_ms = ts.times_ms[k];
    if (!ts.displacement.empty()) st.displacement = ts.displacement[k];
    for (const auto& [name, v] : ts.point_fields) st.point_fields[name] = v[k];
    for (const auto& [name, v] : ts.cell_fields) st.cell_fields[name] = v[k];
    w.append(st);
  }
  w.close();
}

// ---- reader ------------------------------------------------------------------------------

struct TimeSeriesReader::Impl {
  std::string file;
  h5::File f;
  TetMesh mesh;
  std::vector<double> times;
  nlohmann::json metadata = nlohmann::json::object();
  bool disp = false;
  std::vector<std::string> pnames, cnames;

  explicit Impl(const fs::path& h5) : file(h5.string()), f(h5::File::open(h5)) {}
};

namespace {

// Reads the header of the series (everything but the steps) into `s`.
void open_series(TimeSeriesReader::Impl& s) {
  PROHEART_REQUIRE(s.f.has_attribute("/", "format"), s.file, "/@format",
                   "missing: not a proheart time series (expected format \"" << kFormat << "\")");
  const std::string format = s.f.read_string_attribute("/", "format");
  PROHEART_REQUIRE(format == kFormat, s.file, "/@format", "expected \"" << kFormat << "\", got \"" << format << "\"");
  const std::int64_t ver = s.f.read_int_attribute("/", "format_version");
  PROHEART_REQUIRE(ver >= 1 && ver <= kVersion, s.file, "/@format_version", "version " << ver << " is not supported");
  s.mesh.points = s.f.read_matrix<double, 3>("/mesh/points");
  s.mesh.tets = s.f.read_matrix<int, 4>("/mesh/tets");
  require_plausible_points(s.mesh.points, s.file, "/mesh/points");
  check_read_tets(s.mesh, s.file, "/mesh/tets");
  s.times = s.f.read_vector<double>("/times_ms");
  PROHEART_REQUIRE(!s.times.empty(), s.file, "/times_ms", "no steps");
  PROHEART_REQUIRE(s.f.is_group("/steps"), s.file, "/steps", "missing group");
  const std::size_t groups = s.f.members("/steps").size();
  PROHEART_REQUIRE(groups == s.times.size(), s.file, "/times_ms",
                   s.times.size() << " times for " << groups << " step groups in /steps: expected one time per step");
  for (std::size_t k = 0; k < s.times.size(); ++k) {
    PROHEART_REQUIRE(std::isfinite(s.times[k]) && (k == 0 || s.times[k] > s.times[k - 1]), s.file, "/times_ms",
                     "times must be finite and increase (entry " << k << " is " << s.times[k] << ")");
  }
  if (s.f.has_attribute("/", "metadata")) {
    try {
      s.metadata = nlohmann::json::parse(s.f.read_string_attribute("/", "metadata"));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(s.file, "/@metadata", std::string("invalid JSON: ") + e.what());
    }
  }
  const std::string g0 = step_group(0);
  PROHEART_REQUIRE(s.f.is_group(g0), s.file, g0, "missing step group");
  for (const auto& name : s.f.members(g0)) {
    if (name == "displacement") s.disp = true;
    else if (name == "cell") s.cnames = s.f.members(g0 + "/cell");
    else s.pnames.push_back(name);
  }
}

TimeStep read_step(const TimeSeriesReader::Impl& s, std::size_t k);
std::map<std::string, Eigen::VectorXd> read_statics(const TimeSeriesReader::Impl& s);

}  // namespace

TimeSeriesReader::TimeSeriesReader(const fs::path& path) {
  const fs::path h5 = hdf5_path_for(path);
  // libhdf5 can crash or loop on a damaged file: the checking child opens the series and reads
  // the static fields and every step first, exactly as the reader's users do, and discards
  // them. A bad step is the user's error when (if) that step is read, not the reader's: the
  // child only has to survive it.
  h5::check_in_child(h5, [&] {
    Impl s(h5);
    open_series(s);
    try {
      (void)read_statics(s);
    } catch (const InputError&) {
    }
    for (std::size_t k = 0; k < s.times.size(); ++k) {
      try {
        (void)read_step(s, k);
      } catch (const InputError&) {
      }
    }
  });
  impl_ = std::make_unique<Impl>(h5);
  open_series(*impl_);
  warn_if_not_in_its_set(h5);  // a series of another run than the files beside it (core/output_set.h)
}

TimeSeriesReader::~TimeSeriesReader() = default;
const TetMesh& TimeSeriesReader::mesh() const { return impl_->mesh; }
const std::vector<double>& TimeSeriesReader::times_ms() const { return impl_->times; }
const nlohmann::json& TimeSeriesReader::metadata() const { return impl_->metadata; }
bool TimeSeriesReader::has_displacement() const { return impl_->disp; }
std::vector<std::string> TimeSeriesReader::point_field_names() const { return impl_->pnames; }
std::vector<std::string> TimeSeriesReader::cell_field_names() const { return impl_->cnames; }

std::map<std::string, Eigen::VectorXd> TimeSeriesReader::static_point_fields() const {
  return read_statics(*impl_);
}

namespace {
std::map<std::string, Eigen::VectorXd> read_statics(const TimeSeriesReader::Impl& s) {
  std::map<std::string, Eigen::VectorXd> out;
  if (!s.f.is_group("/static")) return out;
  for (const auto& name : s.f.members("/static")) {
    const auto v = s.f.read_vector<double>("/static/" + name, static_cast<std::uint64_t>(s.mesh.points.rows()));
    out[name] = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  return out;
}

}  // namespace

TimeStep TimeSeriesReader::step(std::size_t k) const { return read_step(*impl_, k); }

namespace {
TimeStep read_step(const TimeSeriesReader::Impl& s, std::size_t k) {
  PROHEART_REQUIRE(k < s.times.size(), s.file, "/steps", "step " << k << " out of range (" << s.times.size() << " steps)");
  const std::string g = step_group(k);
  PROHEART_REQUIRE(s.f.is_group(g), s.file, g, "missing step group");
  const auto n = static_cast<std::uint64_t>(s.mesh.points.rows());
  const auto m = static_cast<std::uint64_t>(s.mesh.tets.rows());
  TimeStep st;
  st.time_ms = s.times[k];
  if (s.disp) st.displacement = s.f.read_matrix<double, 3>(g + "/displacement", static_cast<Eigen::Index>(n));
  for (const auto& name : s.pnames) {
    const auto v = s.f.read_vector<double>(g + "/" + name, n);
    st.point_fields[name] = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  for (const auto& name : s.cnames) {
    const auto v = s.f.read_vector<double>(g + "/cell/" + name, m);
    st.cell_fields[name] = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  return st;
}

}  // namespace

TimeSeries read_time_series(const fs::path& path) {
  TimeSeriesReader r(path);
  TimeSeries ts;
  ts.mesh = r.mesh();
  ts.times_ms = r.times_ms();
  ts.metadata = r.metadata();
  ts.static_point_fields = r.static_point_fields();
  for (std::size_t k = 0; k < ts.times_ms.size(); ++k) {
    TimeStep st = r.step(k);
    if (r.has_displacement()) ts.displacement.push_back(std::move(st.displacement));
    for (auto& [name, v] : st.point_fields) ts.point_fields[name].push_back(std::move(v));
    for (auto& [name, v] : st.cell_fields) ts.cell_fields[name].push_back(std::move(v));
  }
  return ts;
}

}  // namespace proheart
