#pragma once
// VTK XML files: PolyData (.vtp, triangle surfaces) and UnstructuredGrid (.vtu, any linear
// cells; proheart writes tetrahedra, VTK cell type 10), with point and cell data arrays.
//
// Writers produce format version 1.0, little-endian, header_type UInt64, uncompressed, in one
// of three encodings (VtkEncoding). Readers accept what VTK 9 and meshio write: ascii, inline
// base64 ("binary") and appended data (raw or base64), header_type UInt32 or UInt64, either byte
// order, uncompressed or zlib-compressed (vtkZLibDataCompressor), every numeric DataArray type.
// One piece per file. Errors are InputError naming the file and the XML element or array
// ("PointData/u: expected 1200 tuples of 3 components, got 1000").

#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/types.h"
#include "surface/tri_mesh.h"

namespace proheart {

/// Named data arrays on points or cells: one row per point (or cell), one column per component
/// (1 = scalar, 3 = vector, ...). Values are doubles in memory whatever the stored type.
using FieldMap = std::map<std::string, Eigen::MatrixXd>;

/// How array values are stored in a written file.
enum class VtkEncoding {
  appended_raw,  ///< binary after the XML in an AppendedData section (smallest, fastest)
  base64,        ///< inline base64 in each DataArray ("binary"; the file stays valid XML)
  ascii          ///< decimal text (17 significant digits for Float64: exact round trip)
};

struct VtkWriteOptions {
  VtkEncoding encoding = VtkEncoding::appended_raw;
  /// Fields (point or cell data) written as Int32 instead of Float64, e.g. {"label", "aha"};
  /// their values must be integers in range.
  std::set<std::string> int32_fields;
  /// Text written as an XML comment after the declaration (VTK and our reader skip it); the
  /// tools put there the JSON of how the file was made. "--" is written "-\u002d" (valid in a
  /// JSON string, not allowed inside an XML comment).
  std::string comment;
};

/// VTK cell type numbers used in proheart.
enum VtkCellType : std::uint8_t { vtk_vertex = 1, vtk_line = 3, vtk_triangle = 5, vtk_quad = 9, vtk_tetra = 10 };

/// A mesh of arbitrary linear cells as an UnstructuredGrid holds it.
struct VtkUnstructured {
  Points points;                           ///< #N by 3 (mm)
  std::vector<std::int64_t> connectivity;  ///< point indices of all cells, concatenated (0-based)
  std::vector<std::int64_t> offsets;       ///< #C: end of each cell in connectivity (VTK convention)
  std::vector<std::uint8_t> types;         ///< #C VTK cell types
  FieldMap point_data;                     ///< rows = #N
  FieldMap cell_data;                      ///< rows = #C
};

/// Writes a .vtu file atomically (temporary name, renamed when complete). Checks that the
/// offsets, types and field row counts agree with the points and cells (internal error if not).
void write_vtu_unstructured(const std::filesystem::path& path, const VtkUnstructured& grid,
                            const VtkWriteOptions& opts = {});

/// Reads a .vtu file (UnstructuredGrid). Checks connectivity indices, offsets, array sizes.
VtkUnstructured read_vtu_unstructured(const std::filesystem::path& path);

/// Writes a triangle surface as .vtp (PolyData with Polys), atomically. point_data rows = #V,
/// cell_data rows = #F.
void write_vtp(const std::filesystem::path& path, const TriMesh& mesh, const FieldMap& point_data = {},
               const FieldMap& cell_data = {}, const VtkWriteOptions& opts = {});

/// Reads a .vtp surface. Polygons with more than three vertices are split into triangle fans
/// (their cell data repeated per triangle, with a warning); Verts and Lines are ignored with a
/// warning; triangle strips are an InputError. point_data / cell_data may be null.
TriMesh read_vtp(const std::filesystem::path& path, FieldMap* point_data = nullptr,
                 FieldMap* cell_data = nullptr);

}  // namespace proheart
