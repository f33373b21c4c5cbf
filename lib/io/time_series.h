#pragma once
// Time series of a simulation or a segmentation on a tetrahedral mesh: displacement and fields
// per saved step (times in ms) in one HDF5 file, with an XDMF 3 temporal collection beside it
// (same stem, .xdmf) that ParaView plays as an animation and meshio.xdmf.TimeSeriesReader reads.
//
// The series file is self-contained: the reference mesh is copied into it once.
// Layout (format "proheart-time-series", version 1):
//   /                       attributes: format, format_version, metadata (JSON string)
//   /mesh/points            N×3 float64 reference positions (mm)
//   /mesh/tets              M×4 int32
//   /times_ms               S float64, strictly increasing
//   /static/<name>          N float64 point fields that do not change (activation time, ms)
//   /steps/<k>/displacement N×3 float64 (mm), when the series has displacement  (k = 000000, ...)
//   /steps/<k>/<name>       N float64 point field (u, sigma_c, ...); attribute time_ms
//   /steps/<k>/cell/<name>  M float64 cell field
// In the XDMF each step is a grid on the reference geometry with a "displacement" Vector
// attribute: ParaView's "Warp By Vector" shows the deformed mesh.

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/types.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// A whole series in memory.
struct TimeSeries {
  TetMesh mesh;                      ///< reference configuration (mm)
  std::vector<double> times_ms;      ///< S saved times (ms), strictly increasing
  std::vector<Points> displacement;  ///< S × (N×3, mm), or empty for a series without motion
  /// Point fields per step: name → S vectors of N values (e.g. "u" dimensionless, "sigma_c" kPa).
  std::map<std::string, std::vector<Eigen::VectorXd>> point_fields;
  /// Cell fields per step: name → S vectors of M values.
  std::map<std::string, std::vector<Eigen::VectorXd>> cell_fields;
  /// Point fields constant in time: name → N values (e.g. "activation_time_ms").
  std::map<std::string, Eigen::VectorXd> static_point_fields;
  nlohmann::json metadata = nlohmann::json::object();
};

/// One saved step for TimeSeriesWriter::append.
struct TimeStep {
  double time_ms = 0;
  Points displacement;  ///< N×3 (mm), or empty when the series has no displacement
  std::map<std::string, Eigen::VectorXd> point_fields;  ///< N values each
  std::map<std::string, Eigen::VectorXd> cell_fields;   ///< M values each
};

struct TimeSeriesWriteOptions {
  int gzip_level = 0;  ///< 0 = none, 1..9
};

/// Streams steps to disk: open, append step after step, close. Nothing but the times is kept
/// in memory. The files are written under temporary names and renamed by close(); a writer
/// destroyed without close() (an exception) removes them, so no half series is left.
/// Every step must carry the same fields as the first one (and displacement iff the first has);
/// times must increase; NaN or infinite values are a NumericalError naming the step and field.
class TimeSeriesWriter {
 public:
  TimeSeriesWriter(const std::filesystem::path& h5, const TetMesh& mesh,
                   const nlohmann::json& metadata = nlohmann::json::object(),
                   const TimeSeriesWriteOptions& opts = {});
  ~TimeSeriesWriter();
  TimeSeriesWriter(const TimeSeriesWriter&) = delete;
  TimeSeriesWriter& operator=(const TimeSeriesWriter&) = delete;

  /// Point field constant in time (N values); may be set any time before close().
  void set_static_field(const std::string& name, const Eigen::VectorXd& values);
  /// Adds (replaces) a metadata entry, written at close().
  void set_metadata(const std::string& key, const nlohmann::json& value);
  void append(const TimeStep& step);
  std::size_t step_count() const;
  /// Writes the times and the XDMF, then renames both files into place.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes a whole series (through TimeSeriesWriter).
void write_time_series(const TimeSeries& series, const std::filesystem::path& h5,
                       const TimeSeriesWriteOptions& opts = {});

/// Random access to a series file without loading every step.
class TimeSeriesReader {
 public:
  /// Opens the .h5 (or its .xdmf: the .h5 of the same stem). Checks the format attribute, the
  /// mesh and the times; each step is checked when read.
  explicit TimeSeriesReader(const std::filesystem::path& path);
  ~TimeSeriesReader();
  const TetMesh& mesh() const;
  const std::vector<double>& times_ms() const;
  const nlohmann::json& metadata() const;
  bool has_displacement() const;
  std::vector<std::string> point_field_names() const;
  std::vector<std::string> cell_field_names() const;
  std::map<std::string, Eigen::VectorXd> static_point_fields() const;
  /// Step k (0-based): InputError naming the file and dataset if missing or of the wrong shape.
  TimeStep step(std::size_t k) const;

  struct Impl;  ///< (the implementation's; not for use outside time_series.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

/// Reads a whole series into memory.
TimeSeries read_time_series(const std::filesystem::path& path);

}  // namespace proheart
