#include "surface/surface_from_mask.h"

#include "core/error.h"
#include "surface/decimate.h"
#include "surface/marching_cubes.h"
#include "surface/smoothing.h"

namespace proheart {
namespace {

void check(const SurfaceChainParams& p) {
  PROHEART_REQUIRE(p.smooth >= 0, "", "smooth", "must be >= 0 iterations, got " << p.smooth);
  PROHEART_REQUIRE(p.decimate_faces >= 0, "", "decimate_faces", "must be >= 0 faces, got " << p.decimate_faces);
}

SurfaceChainResult finish(TriMesh surface, const SurfaceChainParams& p, const SurfaceStageCallback& stage) {
  SurfaceChainResult r;
  r.marching_cubes_faces = surface.face_count();
  if (p.smooth > 0) {
    TaubinParams tp;
    tp.iterations = p.smooth;
    taubin_smooth(surface, tp);
  }
  if (stage) stage("marching_cubes");
  if (p.decimate_faces > 0) {
    DecimateParams dp;
    dp.target_faces = p.decimate_faces;
    DecimateResult d = decimate(surface, dp);
    surface = std::move(d.mesh);
    r.hausdorff_mm = d.hausdorff_mm;
    r.mean_distance_mm = d.mean_distance_mm;
  }
  if (stage) stage("decimation");
  r.surface = std::move(surface);
  return r;
}

}  // namespace

SurfaceChainResult surface_from_mask(const Mask3& mask, const SurfaceChainParams& params,
                                     const SurfaceStageCallback& stage) {
  check(params);
  TriMesh s = marching_cubes(mask);
  PROHEART_REQUIRE(s.face_count() > 0, "", "mask", "the region is empty: no voxel is nonzero");
  return finish(std::move(s), params, stage);
}

SurfaceChainResult surface_from_iso(const Image3<float>& image, double iso, const SurfaceChainParams& params,
                                    const SurfaceStageCallback& stage) {
  check(params);
  TriMesh s = marching_cubes(image, iso);
  PROHEART_REQUIRE(s.face_count() > 0, "", "iso", "the region is empty: no voxel above the iso-value " << iso);
  return finish(std::move(s), params, stage);
}

}  // namespace proheart
