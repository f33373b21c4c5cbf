#pragma once
// Marching cubes with guaranteed topology (no CGAL).
//
// The surface of {voxel value > iso} (or of the nonzero voxels of a mask), in the image's world
// frame (mm, through the full index->world affine), with one shared vertex per crossed grid edge
// and faces oriented outward in world space (counter-clockwise seen from outside, so the signed
// volume is positive), also when the affine has a negative determinant.
//
// Topology rule (one consistent rule for every cube, so the output is always closed, edge- and
// vertex-manifold and consistently oriented):
//   - the inside voxels are 6-connected and the outside voxels 26-connected: on an ambiguous face
//     (two diagonal inside corners) the inside corners are separated, and in a cube whose only two
//     outside corners are body-diagonal those two are joined by a tunnel through the cube;
//   - equivalently, the inside region is a regular neighbourhood of the cubical complex of the
//     inside voxel centres (6-neighbour edges, 2x2 squares, 2x2x2 cubes), so the surface's Euler
//     characteristic is 2 * (V - E + F - C) of that complex;
//   - the image is padded conceptually with outside voxels, so a region touching the image border
//     is closed there (those vertices lie half a voxel outside the border voxels).
// The case tables are generated from this rule at first use (see marching_cubes.cpp).
//
// Vertex positions: linear interpolation of the iso-crossing along each grid edge for scalar
// images; edge midpoints for masks and for edges to the conceptual padding.
// Voxel values equal to iso count as outside. NaN voxels count as outside; a NaN voxel next to an
// inside voxel makes the crossing undefined and throws InputError (field "voxel (i,j,k)").

#include <cstdint>

#include "image/image3.h"
#include "surface/tri_mesh.h"

namespace proheart {

/// Surface of {value > iso} of a float image. `iso` in the image's value unit.
/// Returns vertices (#V by 3, world mm) and outward-oriented faces (#F by 3).
TriMesh marching_cubes(const Image3<float>& image, double iso);

/// Surface of the nonzero voxels of a mask (iso 0.5: vertices at edge midpoints).
TriMesh marching_cubes(const Mask3& mask);

/// Surface of {value > iso} for other voxel types (value converted to double before comparing).
/// Instantiated for uint8, int16, uint16, int32, float and double.
template <class T>
TriMesh marching_cubes_of(const Image3<T>& image, double iso);

namespace detail {
/// The generated case table, for tests: for cube case `c` (bit n set when corner n is inside;
/// corner n sits at offset (n&1, (n>>1)&1, (n>>2)&1)), the triangles as triples of cube-edge ids
/// (edge e: axis e/4, and the offsets along the two other axes (in x,y,z order) are bits 0 and 1
/// of e%4), outward-oriented in index space. Returns the number of triangles; `edges` gets 3 per
/// triangle (at most 16 triangles).
int marching_cubes_case(int c, std::int8_t* edges);
}  // namespace detail

}  // namespace proheart
