#pragma once
// Binary morphology with a Euclidean ball whose radius is in mm.
//
// The structuring element is the set of voxel offsets (dx, dy, dz) with
//   (w_x^2 dx^2 + w_y^2 dy^2) + w_z^2 dz^2 <= r^2      (w = ImageGeometry::spacing(), mm)
// so it is round in mm, not in voxels, on anisotropic grids (oblique affines: see the metric
// note of distance_transform.h). Every operation goes through the exact linear-time distance
// transform (within_distance), so its cost is bounded independently of the radius (small radii
// are cheaper still).
//
// Border convention: the mask is taken as background everywhere outside the grid, and each
// operation is the one on the infinite grid, restricted to the image:
//   dilate(M, r) = { x : dist(x, M) <= r }
//   erode(M, r)  = { x : dist(x, not M) > r }, "not M" including the outside of the grid, so a
//                  mask that touches the border shrinks away from it;
//   opening(M, r) = dilate(erode(M, r), r);
//   closing(M, r) = erode(dilate(M, r), r), with the dilation allowed to extend beyond the grid
//                  (computed on a grid padded by floor(r / w_a) voxels), so closing(M) contains M.
// Radius 0 leaves the mask unchanged (as 0/1). Outputs are Mask3 with values 0/1 on the input's
// grid. Masks count voxels != 0 as foreground.

#include <string>

#include "image/image3.h"

namespace proheart {

enum class MorphologyOp { erode, dilate, open, close };

/// Parses "erode", "dilate", "open", "close"; anything else throws InputError (field "op").
MorphologyOp parse_morphology_op(const std::string& name);
const char* to_string(MorphologyOp op);

/// Dilation by a ball of radius `radius_mm` (>= 0, finite; else InputError, field "radius").
Mask3 dilate(const Mask3& mask, double radius_mm);
/// Erosion by a ball of radius `radius_mm`; outside the grid is background.
Mask3 erode(const Mask3& mask, double radius_mm);
/// Opening: erosion then dilation.
Mask3 opening(const Mask3& mask, double radius_mm);
/// Closing: dilation then erosion, on a padded grid so the result contains the mask.
Mask3 closing(const Mask3& mask, double radius_mm);
/// One of the four, by name.
Mask3 morphology(const Mask3& mask, MorphologyOp op, double radius_mm);

/// Largest voxel offset along each index axis inside the ball: floor(radius_mm / w_a), the
/// radius in voxels reported by the tools.
Vec3i ball_radius_voxels(const ImageGeometry& geometry, double radius_mm);

}  // namespace proheart
