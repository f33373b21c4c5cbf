#pragma once
// Image3<T>: a 3D image with its geometry, and Sequence4: a 4D sequence of frames in time.
//
// Voxel (i, j, k) is stored at i + nx * (j + ny * k): x fastest, as NIfTI stores it.
// The 4x4 affine maps the voxel index (i, j, k, 1) to NIfTI world coordinates (mm); it carries
// the spacing (its column norms), the orientation and the origin. Meshes made from an image live
// in this same world frame.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/error.h"
#include "core/types.h"

namespace proheart {

/// Geometry of a 3D voxel grid: dims and index->world affine (mm).
struct ImageGeometry {
  Vec3i dims = Vec3i::Zero();
  Mat4 affine = Mat4::Identity();

  /// Axis-aligned grid with the given spacing (mm) and the world position of voxel (0,0,0).
  static ImageGeometry axis_aligned(const Vec3i& dims, const Vec3& spacing_mm,
                                    const Vec3& origin_mm = Vec3::Zero()) {
    ImageGeometry g;
    g.dims = dims;
    g.affine.setIdentity();
    g.affine.block<3, 3>(0, 0) = spacing_mm.asDiagonal();
    g.affine.block<3, 1>(0, 3) = origin_mm;
    return g;
  }

  std::size_t voxel_count() const {
    return static_cast<std::size_t>(dims.x()) * static_cast<std::size_t>(dims.y()) *
           static_cast<std::size_t>(dims.z());
  }
  /// Voxel size along each index axis (mm): the column norms of the affine's linear part.
  Vec3 spacing() const { return affine.block<3, 3>(0, 0).colwise().norm().transpose(); }
  /// Voxel volume (mm^3): |det| of the affine's linear part.
  double voxel_volume() const { return std::abs(affine.block<3, 3>(0, 0).determinant()); }

  Vec3 index_to_world(const Vec3& ijk) const {
    return affine.block<3, 3>(0, 0) * ijk + affine.block<3, 1>(0, 3);
  }
  Vec3 world_to_index(const Vec3& xyz) const {
    return affine.block<3, 3>(0, 0).inverse() * (xyz - affine.block<3, 1>(0, 3));
  }
  bool inside(const Vec3i& ijk) const {
    return (ijk.array() >= 0).all() && (ijk.array() < dims.array()).all();
  }
  bool same_grid(const ImageGeometry& o, double tol_mm = 1e-6) const {
    return dims == o.dims && (affine - o.affine).cwiseAbs().maxCoeff() <= tol_mm;
  }
};

template <class T>
class Image3 {
 public:
  using value_type = T;

  Image3() = default;
  explicit Image3(const ImageGeometry& geometry, T fill = T{})
      : geometry_(geometry), data_(geometry.voxel_count(), fill) {
    PROHEART_ASSERT((geometry.dims.array() >= 0).all(), "negative image dims");
  }
  Image3(const Vec3i& dims, const Vec3& spacing_mm, T fill = T{})
      : Image3(ImageGeometry::axis_aligned(dims, spacing_mm), fill) {}

  /// An image on the same grid with another voxel type.
  template <class U>
  Image3<U> like(U fill = U{}) const {
    return Image3<U>(geometry_, fill);
  }

  const ImageGeometry& geometry() const { return geometry_; }
  const Vec3i& dims() const { return geometry_.dims; }
  int nx() const { return geometry_.dims.x(); }
  int ny() const { return geometry_.dims.y(); }
  int nz() const { return geometry_.dims.z(); }
  const Mat4& affine() const { return geometry_.affine; }
  void set_affine(const Mat4& a) { geometry_.affine = a; }
  Vec3 spacing() const { return geometry_.spacing(); }
  double voxel_volume() const { return geometry_.voxel_volume(); }
  Vec3 index_to_world(const Vec3& ijk) const { return geometry_.index_to_world(ijk); }
  Vec3 world_to_index(const Vec3& xyz) const { return geometry_.world_to_index(xyz); }
  bool inside(int i, int j, int k) const { return geometry_.inside(Vec3i(i, j, k)); }

  std::size_t size() const { return data_.size(); }
  bool empty() const { return data_.empty(); }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(nx()) *
               (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny()) * static_cast<std::size_t>(k));
  }
  T& operator()(int i, int j, int k) { return data_[index(i, j, k)]; }
  const T& operator()(int i, int j, int k) const { return data_[index(i, j, k)]; }
  T& operator[](std::size_t n) { return data_[n]; }
  const T& operator[](std::size_t n) const { return data_[n]; }

  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  std::vector<T>& voxels() { return data_; }
  const std::vector<T>& voxels() const { return data_; }
  void fill(T v) { std::fill(data_.begin(), data_.end(), v); }

 private:
  ImageGeometry geometry_;
  std::vector<T> data_;
};

/// The voxel nearest (Euclidean, in index units) to the continuous index `u` among those within
/// Chebyshev distance `r` of the voxel rounded from `u` whose value satisfies `pred`; false if
/// none (or `u` is farther than r voxels outside the grid).
template <class T, class Pred>
bool nearest_voxel_where(const Image3<T>& img, const Vec3& u, int r, Pred&& pred, Vec3i& found) {
  if (!((u.array() > -r - 1).all() && (u.array() < img.dims().template cast<double>().array() + r + 1).all()))
    return false;
  const Vec3i c(static_cast<int>(std::lround(u.x())), static_cast<int>(std::lround(u.y())),
                static_cast<int>(std::lround(u.z())));
  double best = -1;
  for (int k = c.z() - r; k <= c.z() + r; ++k)
    for (int j = c.y() - r; j <= c.y() + r; ++j)
      for (int i = c.x() - r; i <= c.x() + r; ++i) {
        if (!img.inside(i, j, k) || !pred(img(i, j, k))) continue;
        const double d = (Vec3(i, j, k) - u).squaredNorm();
        if (best < 0 || d < best) {
          best = d;
          found = Vec3i(i, j, k);
        }
      }
  return best >= 0;
}

using Mask3 = Image3<std::uint8_t>;   ///< binary mask: 0 outside, nonzero inside
using Labels3 = Image3<std::int32_t>;  ///< label image
/// A field of 3-vectors (fibre directions from an atlas or DTI): one vector per voxel, its
/// components in the world frame (NIfTI RAS, mm axes), not along the index axes.
using VectorImage3 = Image3<Eigen::Vector3f>;

/// A 4D sequence: frames on one grid, with their acquisition times (ms).
struct Sequence4 {
  std::vector<Image3<float>> frames;
  std::vector<double> times_ms;  ///< one per frame, increasing

  std::size_t size() const { return frames.size(); }
};

}  // namespace proheart
