#pragma once
// A box ("slab") label image: the simplest phantom, for conduction-velocity measurements on
// slabs meshed the way users mesh (mesh-from-image), where planar fronts have a known direction.

#include "core/types.h"
#include "image/image3.h"

namespace proheart {

/// Label image (1 mm voxels, label 1 inside, 0 outside, `margin` empty voxels around) of the box
/// size_mm = (lx, ly, lz) centred in the grid and rotated by `angle_deg` about z: a voxel centre
/// is inside when its coordinates in the box's frame (u along the rotated x, v along the rotated
/// y) satisfy |u| <= lx/2, |v| <= ly/2, |z| <= lz/2. The grid is the box's axis-aligned bounding
/// box plus the margin, origin 0.
Labels3 box_labels(const Vec3& size_mm, double angle_deg, int margin = 3);

}  // namespace proheart
