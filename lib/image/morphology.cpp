#include "image/morphology.h"

#include <cmath>
#include <cstring>

#include "image/distance_transform.h"

namespace proheart {

MorphologyOp parse_morphology_op(const std::string& name) {
  if (name == "erode") return MorphologyOp::erode;
  if (name == "dilate") return MorphologyOp::dilate;
  if (name == "open") return MorphologyOp::open;
  if (name == "close") return MorphologyOp::close;
  throw InputError("", "op", "expected erode, dilate, open or close, got '" + name + "'");
}

const char* to_string(MorphologyOp op) {
  switch (op) {
    case MorphologyOp::erode: return "erode";
    case MorphologyOp::dilate: return "dilate";
    case MorphologyOp::open: return "open";
    case MorphologyOp::close: return "close";
  }
  return "?";
}

namespace {

void require_radius(double radius_mm) {
  PROHEART_REQUIRE(std::isfinite(radius_mm) && radius_mm >= 0, "", "radius",
                   "must be a finite distance >= 0 mm, got " << radius_mm);
}

Mask3 binarised(const Mask3& mask) {
  Mask3 out(mask.geometry());
  for (std::size_t n = 0; n < mask.size(); ++n) out[n] = mask[n] != 0 ? 1 : 0;
  return out;
}

}  // namespace

Vec3i ball_radius_voxels(const ImageGeometry& geometry, double radius_mm) {
  require_radius(radius_mm);
  const Vec3 w = geometry.spacing();
  const double r2 = radius_mm * radius_mm;
  Vec3i p;
  for (int a = 0; a < 3; ++a) {
    const double w2 = w[a] * w[a];
    int d = static_cast<int>(std::floor(radius_mm / w[a]));
    // Settle the rounding with the same comparison the distance transform makes.
    while (d > 0 && w2 * (static_cast<double>(d) * d) > r2) --d;
    while (w2 * (static_cast<double>(d + 1) * (d + 1)) <= r2) ++d;
    p[a] = d;
  }
  return p;
}

Mask3 dilate(const Mask3& mask, double radius_mm) {
  require_radius(radius_mm);
  if (radius_mm == 0) return binarised(mask);
  WithinDistanceParams p;
  p.features_are_zero_voxels = false;
  p.outside_is_feature = false;
  p.within_value = 1;
  p.beyond_value = 0;
  return within_distance(mask, radius_mm, p);
}

Mask3 erode(const Mask3& mask, double radius_mm) {
  require_radius(radius_mm);
  if (radius_mm == 0) return binarised(mask);
  // Complement of the dilation of the complement; the outside belongs to the complement.
  WithinDistanceParams p;
  p.features_are_zero_voxels = true;
  p.outside_is_feature = true;
  p.within_value = 0;
  p.beyond_value = 1;
  return within_distance(mask, radius_mm, p);
}

Mask3 opening(const Mask3& mask, double radius_mm) {
  return dilate(erode(mask, radius_mm), radius_mm);
}

Mask3 closing(const Mask3& mask, double radius_mm) {
  require_radius(radius_mm);
  if (radius_mm == 0 || mask.empty()) return binarised(mask);
  // The dilation reaches at most pad_a voxels beyond the grid; outside the padded grid it is
  // empty, so eroding on the padded grid with its outside as background is exact.
  const Vec3i pad = ball_radius_voxels(mask.geometry(), radius_mm);
  const Vec3i n = mask.dims();
  ImageGeometry pg = mask.geometry();
  pg.dims = n + 2 * pad;
  pg.affine.block<3, 1>(0, 3) = mask.index_to_world(-pad.cast<double>());
  Mask3 padded(pg, 0);
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j) {
      const std::uint8_t* src = &mask(0, j, k);
      std::uint8_t* dst = &padded(pad.x(), j + pad.y(), k + pad.z());
      for (int i = 0; i < n.x(); ++i) dst[i] = src[i] != 0 ? 1 : 0;
    }
  const Mask3 closed = erode(dilate(padded, radius_mm), radius_mm);
  Mask3 out(mask.geometry());
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      std::memcpy(&out(0, j, k), &closed(pad.x(), j + pad.y(), k + pad.z()),
                  static_cast<std::size_t>(n.x()));
  return out;
}

Mask3 morphology(const Mask3& mask, MorphologyOp op, double radius_mm) {
  switch (op) {
    case MorphologyOp::erode: return erode(mask, radius_mm);
    case MorphologyOp::dilate: return dilate(mask, radius_mm);
    case MorphologyOp::open: return opening(mask, radius_mm);
    case MorphologyOp::close: return closing(mask, radius_mm);
  }
  PROHEART_ASSERT(false, "unknown morphology op");
}

}  // namespace proheart
