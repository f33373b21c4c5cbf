#pragma once
// Bounds on geometry read from files. A heart is ~100 mm across and scanners work in [0.01, 10]
// mm voxels; values far outside these bounds are corrupt headers or hostile files, and let them
// through and CGAL or the rasterisers run unbounded (1e308) or die of SIGFPE. Every reader
// checks coordinates, spacings and affines against these at read time and throws InputError
// naming the file and the field.
//
//   |coordinate| <= 1e6 mm (1 km)            points of meshes and surfaces, image origins
//   voxel spacing in [1e-6, 1e4] mm           lengths of an affine's columns, ElementSpacing

#include <Eigen/Core>

#include <cmath>
#include <string>

#include "core/error.h"

namespace proheart {

inline constexpr double kMaxCoordinateMm = 1e6;
inline constexpr double kMinSpacingMm = 1e-6;
inline constexpr double kMaxSpacingMm = 1e4;

/// True if x is finite and |x| <= kMaxCoordinateMm.
inline bool plausible_coordinate(double x) { return std::isfinite(x) && std::abs(x) <= kMaxCoordinateMm; }

/// True if s is finite and in [kMinSpacingMm, kMaxSpacingMm].
inline bool plausible_spacing(double s) { return std::isfinite(s) && s >= kMinSpacingMm && s <= kMaxSpacingMm; }

/// InputError(file, field) unless every coefficient of `p` is a plausible coordinate; `what`
/// names the row ("point", "vertex") in the message.
template <class Derived>
void require_plausible_points(const Eigen::MatrixBase<Derived>& p, const std::string& file,
                              const std::string& field, const char* what = "point") {
  for (Eigen::Index i = 0; i < p.rows(); ++i)
    for (Eigen::Index k = 0; k < p.cols(); ++k)
      PROHEART_REQUIRE(plausible_coordinate(p(i, k)), file, field,
                       what << " " << i << " has coordinate " << p(i, k) << ": expected a finite value within +-"
                            << kMaxCoordinateMm << " mm");
}

/// InputError(file, field) unless the 4x4 index -> world affine has finite entries, column
/// lengths (voxel spacings) in [kMinSpacingMm, kMaxSpacingMm] and a plausible origin.
template <class Derived>
void require_plausible_affine(const Eigen::MatrixBase<Derived>& a, const std::string& file,
                              const std::string& field) {
  PROHEART_REQUIRE(a.allFinite(), file, field, "the affine has non-finite entries");
  for (int c = 0; c < 3; ++c) {
    const double s = a.col(c).head(3).stableNorm();  // 1e200 squared overflows norm()
    PROHEART_REQUIRE(plausible_spacing(s), file, field,
                     "voxel spacing " << s << " mm along axis " << c << ": expected " << kMinSpacingMm << " to "
                                      << kMaxSpacingMm << " mm");
  }
  for (int r = 0; r < 3; ++r)
    PROHEART_REQUIRE(plausible_coordinate(a(r, 3)), file, field,
                     "origin coordinate " << a(r, 3) << " mm: expected within +-" << kMaxCoordinateMm << " mm");
}

}  // namespace proheart
