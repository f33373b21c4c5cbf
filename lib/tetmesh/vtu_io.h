#pragma once
// Tetrahedral meshes as VTK XML UnstructuredGrid (.vtu): VTK cell type 10 (tetra), with point
// and cell data. The format itself (encodings, compression, validation) is surface/vtk_xml.h.

#include <filesystem>
#include <vector>

#include "surface/vtk_xml.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// Writes `mesh` as .vtu atomically: points (#N by 3, mm), tets as VTK_TETRA with the vertex
/// order of `mesh.tets` (VTK's tetra orientation matches ours: det[p1-p0,p2-p0,p3-p0] > 0).
/// point_data rows = #N, cell_data rows = #M; fields named in opts.int32_fields are Int32.
void write_vtu(const std::filesystem::path& path, const TetMesh& mesh, const FieldMap& point_data = {},
               const FieldMap& cell_data = {}, const VtkWriteOptions& opts = {});

/// Options for reading a tetrahedral mesh (VTU or medit).
struct TetReadOptions {
  /// Inverted tets (negative signed volume) are an InputError naming the element unless this
  /// is set, in which case they are re-oriented (vertices 2 and 3 swapped) with a warning —
  /// meshes from other tools sometimes use the opposite convention throughout.
  bool reorient_inverted = false;
  /// A tet whose |signed volume| is below this fraction of the mean |volume| is "flat": always
  /// an InputError.
  double flat_relative_volume = 1e-12;
};

/// Reads a .vtu file holding tetrahedra. Cells of other types (vertices, lines, triangles: the
/// boundary faces some writers add) are dropped with a warning, together with their rows of
/// cell data; a file with no tetrahedra, a cell of a volume type other than tetra, or a
/// flat/inverted tet (see TetReadOptions) is an InputError naming the file and the cell.
/// point_data / cell_data (may be null) receive the arrays (cell rows = the kept tets).
TetMesh read_vtu(const std::filesystem::path& path, FieldMap* point_data = nullptr, FieldMap* cell_data = nullptr,
                 const TetReadOptions& opts = {});

/// Checks `mesh` as read from `file`: indices in range, no flat tets, and inverted tets either
/// reoriented (opts.reorient_inverted, warning) or an InputError "tet 12 is inverted (volume
/// -0.3 mm³)". `field` names the tet list in messages. Returns the number of reoriented tets.
std::size_t check_read_tets(TetMesh& mesh, const std::string& file, const std::string& field,
                            const TetReadOptions& opts = {});

}  // namespace proheart
