#pragma once
// The surface chain shared by surface-from-mask and mesh-from-image (and the Python module):
// marching cubes (closed, manifold, in the image's world mm) -> optional Taubin smoothing ->
// optional decimation (CGAL edge collapse), with the decimation's distance to the surface it
// simplified.

#include <cstddef>
#include <functional>

#include "image/image3.h"
#include "surface/tri_mesh.h"

namespace proheart {

struct SurfaceChainParams {
  int smooth = 0;          ///< Taubin lambda|mu iterations (0 = none)
  int decimate_faces = 0;  ///< faces after decimation (0 = no decimation)
};

struct SurfaceChainResult {
  TriMesh surface;
  std::size_t marching_cubes_faces = 0;
  /// Decimation error against the (smoothed) marching-cubes surface, mm; 0 without decimation.
  double hausdorff_mm = 0, mean_distance_mm = 0;
};

/// Called after "marching_cubes" (smoothing included) and "decimation".
using SurfaceStageCallback = std::function<void(const char* stage)>;

/// The surface of the nonzero voxels of `mask`. Throws InputError (field "smooth",
/// "decimate_faces") for negative counts, and (field "mask") when the mask is empty.
SurfaceChainResult surface_from_mask(const Mask3& mask, const SurfaceChainParams& params,
                                     const SurfaceStageCallback& stage = {});

/// The surface of {value > iso} of a scalar image; field "iso" when that region is empty.
SurfaceChainResult surface_from_iso(const Image3<float>& image, double iso, const SurfaceChainParams& params,
                                    const SurfaceStageCallback& stage = {});

}  // namespace proheart
