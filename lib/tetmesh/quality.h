#pragma once
// Quality measures of a tetrahedral mesh.

#include <vector>

#include <nlohmann/json.hpp>

#include "tetmesh/tet_mesh.h"

namespace proheart {

/// Quality summary of a tet mesh. Dihedral angles are the 6 interior angles between face
/// planes of each tet (degrees). The radius-edge ratio is circumradius / shortest edge
/// (sqrt(6)/4 = 0.612 for a regular tet, large for needles and caps; a sliver can have a small
/// ratio, which is why the dihedral angles are reported too).
struct TetQuality {
  Eigen::Index tets = 0;
  double volume_mm3 = 0;      ///< total signed volume (mm^3)
  double min_volume_mm3 = 0;  ///< smallest signed tet volume (mm^3), negative if inverted
  double min_dihedral_deg = 0, max_dihedral_deg = 0;
  double max_radius_edge_ratio = 0, mean_radius_edge_ratio = 0;  ///< over non-flat tets
  int inverted = 0;  ///< tets with signed volume < 0 (and not flat)
  int flat = 0;      ///< tets with |6 volume| <= 1e-12 * (longest edge)^3
  std::vector<int> dihedral_histogram;  ///< 18 bins of 10 degrees over 0..180, all 6 angles of each tet
  double mean_edge_mm = 0;  ///< mean length of the tets' edges, each tet counting its 6 edges
};

/// Measures `mesh`. An empty mesh gives zeros and an 18-bin zero histogram.
TetQuality tet_quality(const TetMesh& mesh);

/// JSON object with the fields of TetQuality under their names.
nlohmann::json to_json(const TetQuality& q);

/// The triangles on the boundary of `mesh` (faces belonging to one tet only), oriented outward
/// (counter-clockwise seen from outside) for positively oriented tets. #B by 3, indexing
/// mesh.points. Throws InputError (field "tets") if a face is shared by more than two tets.
Triangles boundary_faces(const TetMesh& mesh);

}  // namespace proheart
