#pragma once
// XDMF 3 light-data files that point into HDF5 datasets, so ParaView (Xdmf3 reader), VisIt and
// meshio open proheart's .h5 containers. One uniform tetrahedral grid (the heart model) or a
// temporal collection of such grids (a time series, one Grid per saved step with <Time>).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/hdf5.h"

namespace proheart {

/// A reference to an HDF5 dataset: "<h5_file>:<dataset>" with its shape and XDMF number type.
struct XdmfDataItem {
  std::string h5_file;               ///< file name relative to the .xdmf (normally just the name)
  std::string dataset;               ///< "/mesh/points"
  std::vector<std::uint64_t> dims;   ///< row-major shape
  std::string number_type = "Float"; ///< Float, Int, UInt, Char, UChar
  int precision = 8;                 ///< bytes per value
};

/// A data item for dataset `dataset` of the open file `f`, referenced as `h5_file` (shape and
/// type taken from the file).
XdmfDataItem xdmf_item(const h5::File& f, const std::string& h5_file, const std::string& dataset);

struct XdmfAttribute {
  std::string name;
  std::string center = "Node";  ///< Node or Cell
  std::string type = "Scalar";  ///< Scalar, Vector, Tensor, Matrix
  XdmfDataItem data;
};

/// One uniform grid: tetrahedra on points, with attributes and an optional time (ms).
struct XdmfGrid {
  std::string name;
  XdmfDataItem points;  ///< N×3 float64
  XdmfDataItem cells;   ///< M×4 integer (topology `topology_type`)
  std::string topology_type = "Tetrahedron";
  std::vector<XdmfAttribute> attributes;
  std::optional<double> time_ms;
};

/// The XDMF 3 document: one grid, or (temporal = true) a temporal collection of the grids.
std::string xdmf_document(const std::vector<XdmfGrid>& grids, bool temporal,
                          const std::string& collection_name = "TimeSeries");

/// The .xdmf path beside an .h5 file: same folder and stem.
std::filesystem::path xdmf_path_for(const std::filesystem::path& h5);

}  // namespace proheart
