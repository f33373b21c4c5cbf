#pragma once
// Aligning an atlas (or any image of the myocardium) to a tet mesh: moments for the start, then
// rigid + scale (and optionally affine) iterative closest points between the atlas myocardium's
// surface and the mesh's boundary.
//
// 1. Moments. The mesh's tets and the atlas's myocardium voxels give two centroids and two
//    inertia (covariance) frames; the scale starts at (V_atlas / V_mesh)^(1/3). The frames' axes
//    are known up to order and sign (an anisotropic difference of shape can reorder close
//    moments): 24 proper candidates. When two of the mesh's moments are within 15% only its
//    distinct axis is known: it is sent to each atlas axis either way and turned about itself
//    in 30-degree steps (72 candidates). Screening, coarse to fine: 4 ICP iterations from every
//    candidate on ~1000 points of each surface, 15 from the best four on ~3000; the best of
//    those (least mean distance) is refined on all the points.
// 2. ICP, symmetric and trimmed. The mesh boundary and the atlas surface (marching cubes of
//    the myocardium mask), sampled at their triangles' centroids weighted by area, are paired both ways by exact nearest points (core/point_grid.h); pairs farther
//    than trim_factor x the median pair distance are dropped (so parts that one shape has and
//    the other lacks, such as a base cut at another height, do not pull); the map is then
//    solved in closed form: weighted Umeyama (rotation, isotropic scale, translation) for
//    rigid + scale, weighted least squares for affine. It stops when an iteration moves the
//    corners of the mesh's bounding box by less than tolerance_mm.
// The map found goes from the MESH to the ATLAS world frame: an atlas voxel centre y lies at
// mesh_to_atlas.inverse()(y) in the mesh.

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "core/types.h"
#include "image/image3.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// x' = A x + b (mm).
struct AffineMap {
  Mat3 A = Mat3::Identity();
  Vec3 b = Vec3::Zero();

  Vec3 operator()(const Vec3& x) const { return A * x + b; }
  AffineMap inverse() const;
  /// The 4 x 4 homogeneous matrix.
  Mat4 matrix() const;
  static AffineMap from_matrix(const Mat4& m);
  /// Isotropic scale |det A|^(1/3).
  double scale() const { return std::cbrt(std::abs(A.determinant())); }
};

enum class AlignMethod {
  none,         ///< the atlas is already in the mesh's world frame (identity)
  rigid_scale,  ///< rotation, isotropic scale and translation
  affine,       ///< rigid + scale first, then a general affine refinement
};

/// "none", "rigid+scale" (or "similarity"), "affine" (InputError, field `field`, otherwise).
AlignMethod parse_align_method(const std::string& s, const std::string& field = "--align");
std::string to_string(AlignMethod m);

struct AlignParams {
  AlignMethod method = AlignMethod::rigid_scale;
  int max_iterations = 200;
  double tolerance_mm = 1e-3;  ///< stop when an iteration moves the mesh's bounding-box corners by less
  double trim_factor = 3;      ///< drop pairs farther than this many median pair distances
};

struct AtlasAlignment {
  AffineMap mesh_to_atlas;      ///< mesh world (mm) -> atlas world (mm)
  AlignMethod method = AlignMethod::rigid_scale;
  double rms_mm = 0;            ///< RMS distance of the kept pairs at the end
  double mean_mm = 0;           ///< mean distance from the mesh boundary to the atlas surface
  double kept_fraction = 1;     ///< pairs kept by the trimming at the end
  int iterations = 0;
  int candidates = 0;           ///< moment frames tried

  nlohmann::json to_json() const;
};

/// The mesh -> atlas map from AtlasAlignment::to_json()'s "mesh_to_atlas" (a 4 x 4 array of
/// rows). InputError(source, field) if it is not one, or not invertible.
AffineMap affine_map_from_json(const nlohmann::json& rows, const std::string& source, const std::string& field);

/// Aligns the atlas myocardium `atlas_mask` (nonzero voxels) to `mesh`. `source` names the
/// atlas file in errors. Throws InputError if the mask is empty, or (field "alignment") if the
/// result is degenerate (scale beyond [0.2, 5]).
AtlasAlignment align_atlas_to_mesh(const TetMesh& mesh, const Mask3& atlas_mask, const AlignParams& params = {},
                                   const std::string& source = "atlas");

/// The same on two weighted point sets, for tests and other callers: aligns `moving` (mesh side)
/// onto `fixed` (atlas side), starting from `start`, and returns the map moving -> fixed.
AtlasAlignment icp_align(const Points& moving, const Eigen::VectorXd& moving_weights, const Points& fixed,
                         const Eigen::VectorXd& fixed_weights, const AffineMap& start, const AlignParams& params);

/// Weighted closed-form fits of y_k ~ T(x_k): similarity (Umeyama 1991) and affine.
AffineMap fit_similarity(const Points& x, const Points& y, const Eigen::VectorXd& w);
AffineMap fit_affine(const Points& x, const Points& y, const Eigen::VectorXd& w);

}  // namespace proheart
