#include "image/resample.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

namespace proheart {

ImageGeometry resampled_geometry(const ImageGeometry& geometry, const Vec3& spacing_mm) {
  for (int a = 0; a < 3; ++a)
    PROHEART_REQUIRE(std::isfinite(spacing_mm[a]) && spacing_mm[a] > 0, "", "spacing",
                     "must be > 0 mm on each axis, got " << spacing_mm.transpose());
  const Vec3 w = geometry.spacing();
  ImageGeometry g = geometry;
  Vec3 first;  // old index of the new voxel (0, 0, 0)
  for (int a = 0; a < 3; ++a) {
    PROHEART_REQUIRE(w[a] > 0, "", "affine", "column " << a << " of the affine is zero");
    const double ratio = spacing_mm[a] / w[a];
    const double extent = geometry.dims[a] * w[a];
    g.dims[a] = geometry.dims[a] == 0
                    ? 0
                    : std::max(1, static_cast<int>(std::lround(extent / spacing_mm[a])));
    g.affine.block<3, 1>(0, a) = geometry.affine.block<3, 1>(0, a) * ratio;
    first[a] = -0.5 + 0.5 * ratio;
  }
  g.affine.block<3, 1>(0, 3) = geometry.index_to_world(first);
  return g;
}

namespace {

template <class T>
T from_double(double v) {
  if constexpr (std::is_integral_v<T>) {
    const double lo = static_cast<double>(std::numeric_limits<T>::min());
    const double hi = static_cast<double>(std::numeric_limits<T>::max());
    return static_cast<T>(std::clamp(std::nearbyint(v), lo, hi));
  } else {
    return static_cast<T>(v);
  }
}

}  // namespace

template <class T>
Image3<T> resample_to_spacing(const Image3<T>& image, const Vec3& spacing_mm,
                              Interpolation interpolation) {
  const ImageGeometry g = resampled_geometry(image.geometry(), spacing_mm);
  Image3<T> out(g);
  if (out.empty() || image.empty()) return out;
  const Vec3 w = image.spacing();
  // Per axis: for each new index, the two old indices and the weight of the second.
  std::vector<int> i0[3], i1[3];
  std::vector<double> t[3];
  for (int a = 0; a < 3; ++a) {
    const int n = image.dims()[a];
    const double ratio = spacing_mm[a] / w[a];
    const int m = g.dims[a];
    i0[a].resize(m);
    i1[a].resize(m);
    t[a].resize(m);
    for (int i = 0; i < m; ++i) {
      const double p = std::clamp(-0.5 + (0.5 + i) * ratio, 0.0, static_cast<double>(n - 1));
      if (interpolation == Interpolation::nearest) {
        i0[a][i] = i1[a][i] = std::min(n - 1, static_cast<int>(std::floor(p + 0.5)));
        t[a][i] = 0;
      } else {
        const int lo = std::min(static_cast<int>(std::floor(p)), std::max(0, n - 2));
        i0[a][i] = lo;
        i1[a][i] = std::min(lo + 1, n - 1);
        t[a][i] = p - lo;
      }
    }
  }
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j) {
      T* dst = &out(0, j, k);
      if (interpolation == Interpolation::nearest) {
        const T* src = &image(0, i0[1][j], i0[2][k]);
        for (int i = 0; i < g.dims.x(); ++i) dst[i] = src[i0[0][i]];
        continue;
      }
      const T* r00 = &image(0, i0[1][j], i0[2][k]);
      const T* r10 = &image(0, i1[1][j], i0[2][k]);
      const T* r01 = &image(0, i0[1][j], i1[2][k]);
      const T* r11 = &image(0, i1[1][j], i1[2][k]);
      const double ty = t[1][j], tz = t[2][k];
      for (int i = 0; i < g.dims.x(); ++i) {
        const int a = i0[0][i], b = i1[0][i];
        const double tx = t[0][i];
        auto lerp_x = [&](const T* r) {
          return (1 - tx) * static_cast<double>(r[a]) + tx * static_cast<double>(r[b]);
        };
        const double v0 = (1 - ty) * lerp_x(r00) + ty * lerp_x(r10);
        const double v1 = (1 - ty) * lerp_x(r01) + ty * lerp_x(r11);
        dst[i] = from_double<T>((1 - tz) * v0 + tz * v1);
      }
    }
  return out;
}

IndexBox mask_bounding_box(const Mask3& mask) {
  IndexBox b;
  b.lo = mask.dims();
  b.hi = Vec3i::Zero();
  for (int k = 0; k < mask.nz(); ++k)
    for (int j = 0; j < mask.ny(); ++j) {
      const std::uint8_t* row = &mask(0, j, k);
      int first = -1, last = -1;
      for (int i = 0; i < mask.nx(); ++i)
        if (row[i] != 0) {
          if (first < 0) first = i;
          last = i;
        }
      if (first < 0) continue;
      b.lo = b.lo.cwiseMin(Vec3i(first, j, k));
      b.hi = b.hi.cwiseMax(Vec3i(last + 1, j + 1, k + 1));
    }
  if (b.empty()) b = IndexBox{};
  return b;
}

IndexBox grow_box(const IndexBox& box, const ImageGeometry& geometry, double margin_mm) {
  PROHEART_REQUIRE(std::isfinite(margin_mm) && margin_mm >= 0, "", "margin",
                   "must be a finite distance >= 0 mm, got " << margin_mm);
  const Vec3 w = geometry.spacing();
  IndexBox b = box;
  for (int a = 0; a < 3; ++a) {
    // The small slack keeps an exact multiple of the spacing (e.g. 3 mm at 1.5 mm) exact.
    const int m = static_cast<int>(std::ceil(margin_mm / w[a] - 1e-9));
    b.lo[a] = std::max(0, box.lo[a] - m);
    b.hi[a] = std::min(geometry.dims[a], box.hi[a] + m);
  }
  return b;
}

template <class T>
Image3<T> crop(const Image3<T>& image, const IndexBox& box) {
  IndexBox b;
  b.lo = box.lo.cwiseMax(0);
  b.hi = box.hi.cwiseMin(image.dims());
  PROHEART_REQUIRE(!b.empty(), "", "box",
                   "crop box [" << box.lo.transpose() << "] - [" << box.hi.transpose()
                                << ") is empty inside the grid " << image.dims().transpose());
  ImageGeometry g = image.geometry();
  g.dims = b.size();
  g.affine.template block<3, 1>(0, 3) = image.index_to_world(b.lo.cast<double>());
  Image3<T> out(g);
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      std::memcpy(&out(0, j, k), &image(b.lo.x(), b.lo.y() + j, b.lo.z() + k),
                  sizeof(T) * static_cast<std::size_t>(g.dims.x()));
  return out;
}

template <class T>
Image3<T> crop_to_mask(const Image3<T>& image, const Mask3& mask, double margin_mm) {
  PROHEART_REQUIRE(image.geometry().same_grid(mask.geometry()), "", "mask",
                   "the mask's grid differs from the image's (dims " << mask.dims().transpose()
                                                                     << " vs "
                                                                     << image.dims().transpose()
                                                                     << " or affine)");
  const IndexBox b = mask_bounding_box(mask);
  PROHEART_REQUIRE(!b.empty(), "", "mask", "the mask is empty, nothing to crop to");
  return crop(image, grow_box(b, image.geometry(), margin_mm));
}

#define PROHEART_RESAMPLE_INSTANTIATE(T)                                                   \
  template Image3<T> resample_to_spacing<T>(const Image3<T>&, const Vec3&, Interpolation); \
  template Image3<T> crop<T>(const Image3<T>&, const IndexBox&);                           \
  template Image3<T> crop_to_mask<T>(const Image3<T>&, const Mask3&, double);
PROHEART_RESAMPLE_INSTANTIATE(std::uint8_t)
PROHEART_RESAMPLE_INSTANTIATE(std::int16_t)
PROHEART_RESAMPLE_INSTANTIATE(std::uint16_t)
PROHEART_RESAMPLE_INSTANTIATE(std::int32_t)
PROHEART_RESAMPLE_INSTANTIATE(float)
PROHEART_RESAMPLE_INSTANTIATE(double)
#undef PROHEART_RESAMPLE_INSTANTIATE

}  // namespace proheart
