#pragma once
// TriMesh: a triangle surface in world coordinates (mm).

#include "core/types.h"

namespace proheart {

/// Vertices V (#V by 3, mm) and faces F (#F by 3, 0-based). A closed surface is oriented with
/// counter-clockwise faces seen from outside (normals (v1-v0)x(v2-v0) point outward), so its
/// signed volume is positive.
struct TriMesh {
  Points V;
  Triangles F;

  Eigen::Index vertex_count() const { return V.rows(); }
  Eigen::Index face_count() const { return F.rows(); }
};

}  // namespace proheart
