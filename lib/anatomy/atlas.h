#pragma once
// Atlas labelling of a tet mesh (the seed's section 2.2): each tetrahedron gets the zone of the
// atlas voxels whose centres lie inside it, once the atlas is aligned to the mesh
// (anatomy/atlas_alignment.h).
//
// Rasterisation: the tet's corners are mapped into the atlas's voxel index space (mesh ->
// atlas world -> index); every voxel centre of the corners' bounding box is tested with the
// tet's barycentric coordinates (inside when all are >= -1e-9, so a centre on a shared face
// votes in both tets). The tet takes the zone most of its inside centres have (background
// centres do not vote; ties go to the zone at the centroid, else the smaller zone). A tet that
// contains no myocardium centre (smaller than a voxel, or at the border) takes the zone of the
// voxel nearest its centroid, and if that is background, the nearest myocardium voxel within
// `search_voxels` (Chebyshev distance in voxels); else it stays 0 (unlabelled).

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "anatomy/atlas_alignment.h"
#include "image/image3.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

struct AtlasLabelParams {
  int search_voxels = 3;             ///< fallback search radius for tets outside the atlas myocardium
  double min_labelled_fraction = 0.5;  ///< below this fraction of labelled tet volume: InputError (no overlap)
};

struct AtlasLabelling {
  std::vector<int> labels;              ///< per tet, the atlas zone, 0 = unlabelled
  std::size_t by_vote = 0;              ///< tets labelled by the majority of their voxel centres
  std::size_t by_centroid = 0;          ///< by the voxel at their centroid
  std::size_t by_nearest = 0;           ///< by the nearest myocardium voxel
  std::size_t unlabelled = 0;
  std::map<int, double> zone_volume_ml; ///< mesh volume per zone (mL), zone 0 = unlabelled
  double labelled_fraction = 0;         ///< labelled share of the mesh volume

  nlohmann::json to_json() const;
};

/// Labels every tet of `mesh` from the atlas zone image `zones`, through `mesh_to_atlas`.
/// `source` names the atlas file in errors. Throws InputError (field "overlap") when less than
/// params.min_labelled_fraction of the mesh volume gets a zone: the atlas does not overlap the
/// mesh after alignment.
AtlasLabelling label_tets_from_atlas(const TetMesh& mesh, const Labels3& zones, const AffineMap& mesh_to_atlas,
                                     const AtlasLabelParams& params = {}, const std::string& source = "atlas");

/// The myocardium of a zone image (zones > 0) as a mask.
Mask3 atlas_myocardium(const Labels3& zones);

/// Zone volumes of the atlas itself (mL, voxel count x voxel volume), by zone > 0.
std::map<int, double> atlas_zone_volumes_ml(const Labels3& zones);

}  // namespace proheart
