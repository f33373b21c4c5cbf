#pragma once
// The heart-model file: HDF5 (.h5) with an XDMF 3 file (.xdmf, same stem) beside it that
// ParaView and meshio open.
//
// Layout (format "proheart-heart-model", version 1; h5py: f["mesh/points"][...]):
//   /                  attributes: format (string), format_version (int), metadata (JSON string)
//   /mesh/points       N×3 float64, mm (attribute units = "mm")
//   /mesh/tets         M×4 int32, 0-based, positively oriented (det[p1-p0,p2-p0,p3-p0] > 0)
//   /cells/labels      M int32   anatomical (atlas) zone, 0 = none           (when present)
//   /cells/aha         M int32   AHA segment 1..17, 0 = none                 (when present)
//   /cells/fibres      M×3 float64 unit fibre direction, or zero where none  (when present)
//   /cells/sheets      M×3 float64 unit sheet direction, or zero             (when present)
//   /surfaces/<name>   K×3 int32 outward triangles indexing /mesh/points ("lv_endo", "epi", ...)
// The .xdmf describes one tetrahedral grid with the cell attributes labels, aha (Scalar) and
// fibres, sheets (Vector); the surfaces live in the .h5 only.
// metadata always holds "proheart_version" and "units" {"length": "mm"} (added if absent).

#include <filesystem>

#include "io/heart_model.h"

namespace proheart {

struct HeartModelWriteOptions {
  /// gzip level for the datasets (0 = none; 1..9).
  int gzip_level = 0;
};

/// Writes `model` to `h5` and its XDMF to xdmf_path_for(h5), both atomically (temporary names
/// renamed when complete). The model is validated first as read_heart_model does (InputError
/// naming the output file and dataset).
void write_heart_model(const HeartModel& model, const std::filesystem::path& h5,
                       const HeartModelWriteOptions& opts = {});

/// Reads a heart model from its .h5 (or from its .xdmf: the .h5 of the same stem beside it).
/// Validates: format attribute, shapes (points N×3, tets M×4, per-tet arrays of M rows,
/// surfaces K×3), indices in range, tets neither flat nor inverted, finite points, fibres and
/// sheets unit (|1 - |f|| < 1e-3) or zero, AHA in 0..17, metadata valid JSON. Errors are
/// InputError naming the file and the dataset.
HeartModel read_heart_model(const std::filesystem::path& path);

}  // namespace proheart
