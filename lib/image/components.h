#pragma once
// Connected components of binary masks, keep-largest, and hole filling.
//
// Connectivity 6: voxels sharing a face; 18: a face or an edge; 26: a face, an edge or a corner
// (neighbours in index space, whatever the spacing). Masks count voxels != 0 as foreground.

#include <cstdint>
#include <vector>

#include "image/image3.h"

namespace proheart {

/// Checks that `connectivity` is 6, 18 or 26, else InputError (field "connectivity").
void require_connectivity(int connectivity);

/// The background connectivity that goes with a foreground connectivity, so that surfaces have
/// no leaks: 6 -> 26, 18 -> 6, 26 -> 6.
int complementary_connectivity(int connectivity);

struct Components {
  /// 0 on background, 1..count on the components, numbered in the order their first voxel
  /// appears in storage order (x fastest, then y, then z).
  Labels3 labels;
  int count = 0;
  /// sizes[l] = voxel count of label l (size count + 1; sizes[0] = background voxels).
  std::vector<std::int64_t> sizes;
};

/// Labels the connected components of the foreground (two passes with union-find, linear in
/// the voxels). `connectivity`: 6, 18 or 26.
Components connected_components(const Mask3& mask, int connectivity = 26);

/// The largest component (0/1 mask). Ties go to the component that comes first in storage
/// order. An empty mask gives an empty (all 0) mask.
Mask3 keep_largest_component(const Mask3& mask, int connectivity = 26);

/// Fills the holes of a mask: every background voxel that is not connected to the grid border
/// through background voxels (with the background connectivity complementary_connectivity(
/// `connectivity`) of the foreground connectivity) becomes foreground. Returns a 0/1 mask.
Mask3 fill_holes(const Mask3& mask, int connectivity = 26);

}  // namespace proheart
