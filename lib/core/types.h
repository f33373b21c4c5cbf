#pragma once
// Small shared types. Lengths are in mm, times in ms, everywhere in proheart.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <limits>
#include <numbers>

namespace proheart {

inline constexpr double kPi = std::numbers::pi;

using Vec3 = Eigen::Vector3d;
using Vec3i = Eigen::Vector3i;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

/// #N by 3 list of point positions (mm), row-major so rows are contiguous (as HDF5 stores them).
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F by 3 list of triangle vertex indices (0-based).
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #M by 4 list of tetrahedron vertex indices (0-based).
using Tetrahedra = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;

/// Axis-aligned bounding box (mm). Empty until a point is added.
struct BBox3 {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());

  bool empty() const { return (lo.array() > hi.array()).any(); }
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Vec3 size() const { return empty() ? Vec3::Zero() : Vec3(hi - lo); }
  Vec3 center() const { return 0.5 * (lo + hi); }
  bool contains(const Vec3& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};

/// Bounding box of the rows of a #N by 3 matrix.
inline BBox3 bounding_box(const Points& P) {
  BBox3 b;
  for (Eigen::Index i = 0; i < P.rows(); ++i) b.add(P.row(i).transpose());
  return b;
}

}  // namespace proheart
