#include "analysis/strain.h"

#include <cmath>

#include "core/error.h"

namespace proheart {

Mat3 deformation_gradient(const Vec3& X0, const Vec3& X1, const Vec3& X2, const Vec3& X3,
                          const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3) {
  Mat3 Dm, Ds;
  Dm << X1 - X0, X2 - X0, X3 - X0;
  Ds << x1 - x0, x2 - x0, x3 - x0;
  const double scale = std::max({Dm.col(0).norm(), Dm.col(1).norm(), Dm.col(2).norm()});
  const double det = Dm.determinant();
  PROHEART_REQUIRE(std::abs(det) > 1e-12 * scale * scale * scale, "", "tets",
                   "flat reference tetrahedron (det " << det << " mm^3)");
  return Ds * Dm.inverse();
}

}  // namespace proheart
