#include "image/distance_transform.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace proheart {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Lines are processed in tiles of this many neighbouring lines, so that every cache line read
/// from the volume (64 bytes = 8 doubles) is used whole in the y and z passes.
constexpr int kTile = 16;

/// Scratch of the 1D lower envelope: site positions, values, left boundaries of their cells.
struct Envelope {
  std::vector<double> q, f, z;
  explicit Envelope(int n) : q(n + 3), f(n + 3), z(n + 4) {}
};

/// 1D squared distance of sampled function `in` (n values, +inf = no site):
///   out[i] = min_q in[q] + w2 * (i - q)^2
/// with, if `border`, two extra sites of value 0 at q = -1 and q = n (the outside of the grid as
/// features). Sites above `cap` are ignored and results above `cap` are written as +inf (exact
/// for every result <= cap; cap = +inf gives the plain transform).
inline void envelope_1d(const double* in, int n, double w2, bool border, double cap, double* out,
                        Envelope& e) {
  double* Q = e.q.data();
  double* F = e.f.data();
  double* Z = e.z.data();
  const double inv_2w2 = 0.5 / w2;
  int k = -1;
  auto push = [&](double q, double fq) {
    while (k >= 0) {
      const double dq = q - Q[k];
      const double s = (fq - F[k]) * inv_2w2 / dq + 0.5 * (q + Q[k]);
      if (s > Z[k]) {
        ++k;
        Q[k] = q;
        F[k] = fq;
        Z[k] = s;
        return;
      }
      --k;
    }
    k = 0;
    Q[0] = q;
    F[0] = fq;
    Z[0] = -kInf;
  };
  if (border) push(-1.0, 0.0);
  for (int i = 0; i < n; ++i) {
    const double v = in[i];
    if (v <= cap) push(static_cast<double>(i), v);
  }
  if (border) push(static_cast<double>(n), 0.0);
  if (k < 0) {
    std::fill(out, out + n, kInf);
    return;
  }
  Z[k + 1] = kInf;
  int j = 0;
  for (int i = 0; i < n; ++i) {
    const double x = static_cast<double>(i);
    while (Z[j + 1] < x) ++j;
    const double d = x - Q[j];
    const double r = F[j] + w2 * (d * d);
    out[i] = r <= cap ? r : kInf;
  }
}

/// The three passes. `m`: mask voxels; a voxel is a feature when (m != 0) != feat_zero.
/// `g`: intermediate volume of the same size (may be the final output). `sink(index, d2)` is
/// called once per voxel with its squared distance (mm^2; +inf above cap).
template <class Sink>
void edt_passes(const std::uint8_t* m, const Vec3i& dims, const Vec3& w, bool feat_zero,
                bool outside, double cap, double* g, Sink&& sink) {
  const int nx = dims.x(), ny = dims.y(), nz = dims.z();
  const std::size_t sx = static_cast<std::size_t>(nx);
  const std::size_t sxy = sx * static_cast<std::size_t>(ny);
  const double w2x = w.x() * w.x(), w2y = w.y() * w.y(), w2z = w.z() * w.z();
  const int nmax = std::max({nx, ny, nz});
  Envelope env(nmax);
  std::vector<double> lines_in(static_cast<std::size_t>(kTile) * nmax);
  std::vector<double> lines_out(static_cast<std::size_t>(kTile) * nmax);
  std::vector<int> dist(nx);
  const std::uint8_t want = feat_zero ? 0 : 1;
  // An offset far beyond any grid, so that "no feature" stays recognisable after min().
  const int far = 4 * nmax + 8;

  for (int k = 0; k < nz; ++k) {
    double* slice = g + sxy * static_cast<std::size_t>(k);
    // Pass x: distance to the nearest feature in the row, by two sweeps.
    for (int j = 0; j < ny; ++j) {
      const std::uint8_t* row = m + sxy * static_cast<std::size_t>(k) + sx * static_cast<std::size_t>(j);
      double* out = slice + sx * static_cast<std::size_t>(j);
      int last = outside ? -1 : -far;
      for (int i = 0; i < nx; ++i) {
        if ((row[i] != 0) == (want != 0)) last = i;
        dist[i] = i - last;
      }
      int next = outside ? nx : nx + far;
      for (int i = nx - 1; i >= 0; --i) {
        if ((row[i] != 0) == (want != 0)) next = i;
        const int d = std::min(dist[i], next - i);
        const double dd = static_cast<double>(d);
        const double f = d >= far ? kInf : w2x * (dd * dd);
        out[i] = f <= cap ? f : kInf;
      }
    }
    // Pass y, within the slice, in tiles of kTile columns.
    for (int x0 = 0; x0 < nx; x0 += kTile) {
      const int nb = std::min(kTile, nx - x0);
      for (int j = 0; j < ny; ++j) {
        const double* src = slice + sx * static_cast<std::size_t>(j) + x0;
        for (int b = 0; b < nb; ++b) lines_in[static_cast<std::size_t>(b) * ny + j] = src[b];
      }
      for (int b = 0; b < nb; ++b)
        envelope_1d(&lines_in[static_cast<std::size_t>(b) * ny], ny, w2y, outside, cap,
                    &lines_out[static_cast<std::size_t>(b) * ny], env);
      for (int j = 0; j < ny; ++j) {
        double* dst = slice + sx * static_cast<std::size_t>(j) + x0;
        for (int b = 0; b < nb; ++b) dst[b] = lines_out[static_cast<std::size_t>(b) * ny + j];
      }
    }
  }
  // Pass z, in tiles of kTile neighbouring x.
  for (int j = 0; j < ny; ++j) {
    for (int x0 = 0; x0 < nx; x0 += kTile) {
      const int nb = std::min(kTile, nx - x0);
      const std::size_t base = static_cast<std::size_t>(x0) + sx * static_cast<std::size_t>(j);
      for (int k = 0; k < nz; ++k) {
        const double* src = g + base + sxy * static_cast<std::size_t>(k);
        for (int b = 0; b < nb; ++b) lines_in[static_cast<std::size_t>(b) * nz + k] = src[b];
      }
      for (int b = 0; b < nb; ++b)
        envelope_1d(&lines_in[static_cast<std::size_t>(b) * nz], nz, w2z, outside, cap,
                    &lines_out[static_cast<std::size_t>(b) * nz], env);
      for (int k = 0; k < nz; ++k) {
        const std::size_t idx = base + sxy * static_cast<std::size_t>(k);
        for (int b = 0; b < nb; ++b)
          sink(idx + static_cast<std::size_t>(b), lines_out[static_cast<std::size_t>(b) * nz + k]);
      }
    }
  }
}

Image3<double> squared_edt(const Mask3& mask, bool feat_zero, bool outside) {
  Image3<double> out(mask.geometry(), 0.0);
  if (mask.empty()) return out;
  double* g = out.data();
  edt_passes(mask.data(), mask.dims(), mask.spacing(), feat_zero, outside, kInf, g,
             [g](std::size_t i, double d2) { g[i] = d2; });
  return out;
}

}  // namespace

Image3<double> squared_distance_transform(const Mask3& mask, const DistanceParams& params) {
  return squared_edt(mask, false, params.outside_is_foreground);
}

Image3<double> distance_transform(const Mask3& mask, const DistanceParams& params) {
  Image3<double> d = squared_distance_transform(mask, params);
  for (double& v : d.voxels()) v = std::sqrt(v);
  return d;
}

Image3<double> signed_distance_transform(const Mask3& mask, const DistanceParams& params) {
  Image3<double> out = squared_edt(mask, false, params.outside_is_foreground);
  const Image3<double> in = squared_edt(mask, true, !params.outside_is_foreground);
  for (std::size_t n = 0; n < out.size(); ++n)
    out[n] = mask[n] != 0 ? -std::sqrt(in[n]) : std::sqrt(out[n]);
  return out;
}

Mask3 within_distance(const Mask3& mask, double radius_mm, const WithinDistanceParams& params) {
  PROHEART_REQUIRE(std::isfinite(radius_mm) && radius_mm >= 0, "", "radius",
                   "must be a finite distance >= 0 mm, got " << radius_mm);
  Mask3 out(mask.geometry(), params.beyond_value);
  if (mask.empty()) return out;
  const double r2 = radius_mm * radius_mm;
  // Intermediate squared distances: uninitialised, every voxel is written by the x pass.
  std::unique_ptr<double[]> g(new double[mask.size()]);
  std::uint8_t* o = out.data();
  const std::uint8_t a = params.within_value, b = params.beyond_value;
  edt_passes(mask.data(), mask.dims(), mask.spacing(), params.features_are_zero_voxels,
             params.outside_is_feature, r2, g.get(),
             [o, r2, a, b](std::size_t i, double d2) { o[i] = d2 <= r2 ? a : b; });
  return out;
}

}  // namespace proheart
