#pragma once
// Green-Lagrange strain of linear (P1) tetrahedra between a reference and a deformed
// configuration, and its projections on local directions.

#include "core/types.h"

namespace proheart {

/// Deformation gradient F = dx/dX of the P1 map taking the reference tet (X0..X3, mm) to the
/// deformed tet (x0..x3, mm): F = [x1-x0, x2-x0, x3-x0] [X1-X0, X2-X0, X3-X0]^{-1}. Constant over
/// the tet. Throws InputError if the reference tet is flat (|det| <= 1e-12 of its edge^3).
Mat3 deformation_gradient(const Vec3& X0, const Vec3& X1, const Vec3& X2, const Vec3& X3,
                          const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3);

/// Green-Lagrange strain E = (F^T F - I) / 2 (dimensionless), in the reference frame.
inline Mat3 green_lagrange(const Mat3& F) { return 0.5 * (F.transpose() * F - Mat3::Identity()); }

/// Normal strain along the unit reference direction n: n^T E n (dimensionless; for a fibre of
/// reference length L stretched to l it equals (l^2/L^2 - 1)/2).
inline double normal_strain(const Mat3& E, const Vec3& n) { return n.dot(E * n); }

}  // namespace proheart
