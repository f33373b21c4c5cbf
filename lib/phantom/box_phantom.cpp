#include "phantom/box_phantom.h"

#include <cmath>

namespace proheart {

Labels3 box_labels(const Vec3& size_mm, double angle_deg, int margin) {
  const double lx = size_mm.x(), ly = size_mm.y(), lz = size_mm.z();
  const double c = std::cos(angle_deg * kPi / 180), s = std::sin(angle_deg * kPi / 180);
  const Vec3i dims(static_cast<int>(std::ceil(std::abs(c) * lx + std::abs(s) * ly)) + 2 * margin,
                   static_cast<int>(std::ceil(std::abs(s) * lx + std::abs(c) * ly)) + 2 * margin,
                   static_cast<int>(std::ceil(lz)) + 2 * margin);
  Labels3 L(dims, Vec3(1, 1, 1), 0);
  const Vec3 centre = 0.5 * Vec3(dims.x() - 1, dims.y() - 1, dims.z() - 1);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) {
        const Vec3 d = Vec3(i, j, k) - centre;
        const double u = c * d.x() + s * d.y(), v = -s * d.x() + c * d.y();
        if (std::abs(u) <= 0.5 * lx && std::abs(v) <= 0.5 * ly && std::abs(d.z()) <= 0.5 * lz) L(i, j, k) = 1;
      }
  return L;
}

}  // namespace proheart
