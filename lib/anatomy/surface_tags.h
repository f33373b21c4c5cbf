#pragma once
// Named boundary surfaces of a myocardium tet mesh: lv_endo, rv_endo, epi, base.
//
// Each boundary triangle of the mesh (oriented outward from the myocardium) gets one tag. From
// the label image the mesh came from, a triangle is endocardial when the cavity label lies just
// outside it; otherwise it is epicardial, or basal when it faces the base direction at the base.
// The cavities are open at the base: a triangle on an endocardium's basal rim whose ray leaves
// through the opening looks again across the wall (its normal without the base direction); an
// island of epicardium apart from the main one takes the tag of the triangles around it.
// Every surface has simple boundary loops: where a surface's boundary would pass twice through
// one vertex (a pinch, on coarse meshes), the smallest wedge of triangles around that vertex that
// splits a surface takes a neighbouring wedge's tag, base wedges last.

#include <map>
#include <string>

#include "image/image3.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

using SurfaceMap = std::map<std::string, Triangles>;

struct SurfaceTagParams {
  int lv_blood_label = 2;  ///< label of the LV cavity in the label image
  int rv_blood_label = 3;  ///< label of the RV cavity (absent from the image: no rv_endo)
  /// Farthest distance outside a triangle (mm) at which the cavity label is looked for;
  /// 0 = twice the largest voxel spacing (meshes are smoothed, they do not follow voxel faces).
  double probe_mm = 0;
  /// Base triangles: normal within this angle (degrees) of the basal direction of the LV axis...
  double base_angle_deg = 40;
  /// ...and centroid within this distance (mm) of the most basal point; 0 = max(2 mm, 1 voxel).
  double base_band_mm = 0;
  /// A known base plane (a short-axis stack's basal slice face, where the cavity is open): when
  /// set, the base is the epicardial triangles whose normal is within base_angle_deg of
  /// `base_normal` (unit, pointing out of the heart) and whose centroid is within base_band_mm
  /// (0 = max(2 mm, 1 voxel)) of the plane, instead of the LV axis's basal end (which a round,
  /// dilated LV defines poorly).
  bool has_base_plane = false;
  Vec3 base_point_mm = Vec3::Zero();
  Vec3 base_normal = Vec3::UnitZ();
};

/// Tags the boundary of `mesh` from `labels` (the label image it was made from, same world
/// frame). Returns the triangles of each surface that is not empty, oriented outward from the
/// myocardium, indexing mesh.points. Throws InputError (field "lv_endo") if no boundary
/// triangle faces the LV cavity.
SurfaceMap tag_surfaces_from_labels(const TetMesh& mesh, const Labels3& labels,
                                    const SurfaceTagParams& params = {});

struct GeometryTagParams {
  /// A boundary triangle is endocardial when the ray along its inward-looking side, i.e. from
  /// its centroid along its outward normal, meets the mesh again within this distance (mm).
  double max_cavity_width_mm = 120;
  double base_angle_deg = 40;  ///< as SurfaceTagParams
  double base_band_mm = 3;     ///< as SurfaceTagParams
};

/// Tags the boundary of a mesh without its image: cavity surfaces are the boundary parts that
/// look at the mesh across empty space (ray casting), split into connected components; the LV is
/// the cavity with the thicker wall around it, the RV the other one (if any); the base is the
/// flat part facing the basal direction. Throws InputError if no cavity is found.
SurfaceMap tag_surfaces_from_geometry(const TetMesh& mesh, const GeometryTagParams& params = {});

}  // namespace proheart
