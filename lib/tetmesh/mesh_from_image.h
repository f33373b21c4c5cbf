#pragma once
// The meshing path from an image to a tetrahedral myocardium (what mesh-from-image and the
// Python mesh_from_image run before the anatomy stage):
//   image -> [thick slices: shape-based interpolation] -> myocardium mask (labels or intensity
//   range) -> cleanup (closing, largest connected component) -> marching cubes -> Taubin
//   smoothing -> decimation (surface/surface_from_mask.h) -> tetrahedra (CGAL Mesh_3, polyhedral
//   or labelled-image domain).
//
// Thick slices (cine MRI, slices 8-10 mm apart, ~1.3 mm pixels): marching cubes on such a grid
// gives a staircase of slice-high steps, and Mesh_3 then meets a surface with sharp 90-degree
// edges every slice. When the slice spacing exceeds `thick_ratio` times the in-plane spacing (or
// when asked), the image is first resampled onto near-isotropic voxels by shape-based
// interpolation (image/shape_interpolation.h): a label image label by label, an intensity image
// after its threshold (the mask is interpolated, not the intensities). The label image the mesh
// came from (interpolated when it was) is returned for the surface tags.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "image/image3.h"
#include "image/shape_interpolation.h"
#include "surface/tri_mesh.h"
#include "tetmesh/quality.h"
#include "tetmesh/tet_mesh.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart {

enum class ThickSliceMode {
  automatic,  ///< interpolate when slice spacing > thick_ratio x in-plane spacing
  on,         ///< always interpolate (along the axis of largest spacing)
  off         ///< never
};

/// "auto" | "on" | "off" -> mode; anything else is an InputError naming `field`.
ThickSliceMode parse_thick_slice_mode(const std::string& s, const std::string& field = "thick_slices");
const char* to_string(ThickSliceMode m);

struct MeshFromImageParams {
  /// The myocardium: labels of a label image (used when `threshold` is false), or the intensity
  /// range [lo, hi] of an intensity image.
  std::vector<int> labels;
  bool threshold = false;
  double lo = 0, hi = 0;
  double closing_mm = 0;      ///< morphological closing radius (mm), 0 = none
  bool keep_largest = true;   ///< keep the largest connected component only
  int connectivity = 6;       ///< of those components (6, 18 or 26)
  int smooth = 0;             ///< Taubin smoothing iterations of the surface (0 = none)
  int decimate_faces = 8000;  ///< faces after decimation (0 = none)
  bool label_domain = false;  ///< mesh the mask directly (labelled-image domain)
  TetCriteria criteria = default_criteria();
  /// Thick slices (see the header).
  ThickSliceMode thick_slices = ThickSliceMode::automatic;
  double thick_ratio = 2.0;  ///< slice spacing / in-plane spacing above which `automatic` interpolates
  /// The interpolation's own parameters: target slice spacing (0 = in-plane spacing), and the
  /// apex closure's cavity and wall labels (the tool passes --lv-label and the first --labels).
  ShapeInterpolationParams interpolation;
  /// Smallest dihedral angle (degrees) the tool promises; a mesh with a tet below it is reported
  /// (quality_floor_met false, a warning), not refused.
  double dihedral_floor_deg = 10.0;
  /// For error messages: the image's path and the names of the labels / threshold options.
  std::string source;
  std::string labels_field = "labels", threshold_field = "threshold";

  static TetCriteria default_criteria() {
    TetCriteria c;
    c.facet_size_mm = 3.0;
    c.facet_distance_mm = 0.5;
    c.cell_size_mm = 3.0;
    return c;
  }
};

struct MeshFromImageResult {
  TetMesh mesh;
  TriMesh surface;     ///< the (decimated) surface the tets were made from
  TetQuality quality;
  /// The label image the mesh came from (interpolated if thick slices were), for the surface
  /// tags; empty for an intensity image.
  Labels3 labels;
  std::size_t mask_voxels = 0;
  int mask_components = 0;
  std::size_t marching_cubes_faces = 0;
  double hausdorff_mm = 0, mean_distance_mm = 0;
  bool interpolated = false;
  ShapeInterpolationReport interpolation;  ///< when interpolated
  bool quality_floor_met = true;
  /// quality.json's content (without times and options): quality, surface, points, mask
  /// counts, and the thick-slice record.
  nlohmann::json to_json() const;
};

/// Called after each stage with its name: read_and_select, cleanup, marching_cubes, decimation,
/// tetrahedra (the tools time and report them).
using StageCallback = std::function<void(const char* stage)>;

/// Runs the path on a label image (`params.threshold` false) or an intensity image (true): give
/// the one that applies, the other may be empty. Throws InputError (file params.source, field
/// params.labels_field / threshold_field) when no voxel is selected, and the criteria's and the
/// stages' InputErrors.
MeshFromImageResult mesh_from_image(const Labels3& labels, const Image3<float>& intensity,
                                    const MeshFromImageParams& params, const StageCallback& stage = {});

/// Whether `params` interpolates an image of this geometry (its slice geometry against
/// thick_ratio, or the forced mode).
bool interpolates_thick_slices(const ImageGeometry& geometry, const MeshFromImageParams& params);

/// Tets whose smallest dihedral angle is below `deg`.
Eigen::Index tets_below_dihedral(const TetMesh& mesh, double deg);

}  // namespace proheart
