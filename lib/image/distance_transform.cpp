#include "image/distance_transform.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>

#include <sys/mman.h>
#include <vector>

namespace proheart {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Lines are processed in tiles of this many neighbouring lines, so that every cache line read
/// from the volume (64 bytes = 8 doubles) is used whole in the y and z passes.
constexpr int kTile = 16;

/// Scratch of the 1D lower envelope: site positions, values, left boundaries of their cells,
/// and the reciprocals 1/d of the site gaps (no division in the inner loop).
struct Envelope {
  std::vector<int> q;
  std::vector<double> f, z, inv;
  explicit Envelope(int n) : q(n + 3), f(n + 3), z(n + 4), inv(n + 3) {
    for (int d = 1; d < n + 3; ++d) inv[d] = 1.0 / d;
  }
};

/// 1D squared distance of sampled function `in` (n values, +inf = no site):
///   out[i] = min_q in[q] + w2 * (i - q)^2
/// with, if `border`, two extra sites of value 0 at q = -1 and q = n (the outside of the grid as
/// features). Sites above `cap` are ignored and results above `cap` are written as +inf (exact
/// for every result <= cap; cap = +inf gives the plain transform). The cell boundaries only
/// decide which parabola is evaluated; the value itself is computed as in[q] + w2 * (i-q)^2.
inline void envelope_1d(const double* in, int n, double w2, bool border, double cap, double* out,
                        Envelope& e) {
  int* Q = e.q.data();
  double* F = e.f.data();
  double* Z = e.z.data();
  const double* inv = e.inv.data();
  const double inv_2w2 = 0.5 / w2;
  int k = -1;
  auto push = [&](int q, double fq) {
    while (k >= 0) {
      const double s = (fq - F[k]) * inv_2w2 * inv[q - Q[k]] + 0.5 * (q + Q[k]);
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
  // Inside a run of zeros (features) only the two ends can be nearest to a point outside the
  // run, and a point inside the run is at 0: push the ends only, write 0 inside.
  if (border) push(-1, 0.0);
  for (int i = 0; i < n; ++i) {
    const double v = in[i];
    if (v == 0.0) {
      push(i, 0.0);
      int e = i;
      while (e + 1 < n && in[e + 1] == 0.0) ++e;
      if (e > i) push(e, 0.0);
      i = e;
    } else if (v <= cap) {
      push(i, v);
    }
  }
  if (border) push(n, 0.0);
  if (k < 0) {
    std::fill(out, out + n, kInf);
    return;
  }
  Z[k + 1] = kInf;
  int j = 0;
  for (int i = 0; i < n; ++i) {
    if (in[i] == 0.0) {
      out[i] = 0.0;
      continue;
    }
    const double x = static_cast<double>(i);
    while (Z[j + 1] < x) ++j;
    const double d = static_cast<double>(i - Q[j]);
    const double r = F[j] + w2 * (d * d);
    out[i] = r <= cap ? r : kInf;
  }
}

/// How a line pass is done: the lower envelope (any distance, O(1) per voxel), or, when only
/// distances <= cap matter and the largest useful offset R is small, the exact minimum over the
/// window |d| <= R, vectorised across neighbouring lines (O(R) per voxel, but a few cycles).
/// Windows are used up to kMaxWindow offsets, where they are still faster than the envelope (on
/// 256^3, scripts/bench/bench_morphology.py: erosion at 6 mm = 13-tap windows took about half
/// the time of the envelope passes at 10 mm), so the cost stays bounded by the envelope's.
constexpr int kMaxWindow = 6;

/// The largest integer offset d with w2 * d^2 <= cap (for a finite cap), else -1.
int window_radius(double w2, double cap) {
  if (!std::isfinite(cap)) return -1;
  int d = static_cast<int>(std::floor(std::sqrt(cap / w2)));
  while (d > 0 && w2 * (static_cast<double>(d) * d) > cap) --d;
  while (w2 * (static_cast<double>(d + 1) * (d + 1)) <= cap) ++d;
  return d;
}

/// out[c] = min over |d| <= R, 0 <= i+d < len, of row(i+d)[c] + w2 d^2, for the `count`
/// contiguous values c of line element i (row(s) points at element s of `count` neighbouring
/// lines); plus, if `border`, the outside sites at -1 and len (value 0) when within R.
template <class Row>
inline void window_min_row(Row&& row, int len, int i, int R, double w2, bool border, int count,
                           double* out) {
  const double* self = row(i);
  for (int c = 0; c < count; ++c) out[c] = self[c];
  const int lo = std::max(0, i - R), hi = std::min(len - 1, i + R);
  for (int s = lo; s <= hi; ++s) {
    if (s == i) continue;
    const double d = static_cast<double>(s - i);
    const double add = w2 * (d * d);
    const double* src = row(s);
    for (int c = 0; c < count; ++c) {
      const double v = src[c] + add;
      out[c] = v < out[c] ? v : out[c];
    }
  }
  if (border) {
    const int d = std::min(i + 1, len - i);
    if (d <= R) {
      const double dd = static_cast<double>(d);
      const double v = w2 * (dd * dd);
      for (int c = 0; c < count; ++c) out[c] = v < out[c] ? v : out[c];
    }
  }
}

/// A large scratch array of doubles, uninitialised, on transparent huge pages where the kernel
/// allows it (page faults on 4 KiB pages cost as much as a pass over the volume).
class ScratchVolume {
 public:
  explicit ScratchVolume(std::size_t n) {
    constexpr std::size_t huge = std::size_t{2} << 20;
    bytes_ = (n * sizeof(double) + huge - 1) / huge * huge;
    p_ = static_cast<double*>(std::aligned_alloc(huge, bytes_));
    if (!p_) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    ::madvise(p_, bytes_, MADV_HUGEPAGE);
#endif
  }
  ~ScratchVolume() { std::free(p_); }
  ScratchVolume(const ScratchVolume&) = delete;
  ScratchVolume& operator=(const ScratchVolume&) = delete;
  double* get() { return p_; }

 private:
  double* p_ = nullptr;
  std::size_t bytes_ = 0;
};

/// The three passes. `m`: mask voxels; a voxel is a feature when (m != 0) != feat_zero.
/// `g`: the volume the y pass writes (may be the final output); if null, a scratch volume is
/// used, or only a ring of 2R+1 slices when the z pass is a window. `sink(index, d2, count)`
/// receives the squared distances (mm^2; +inf or any value > cap above cap) of the `count`
/// consecutive voxels from `index` on, each voxel once.
template <class Sink>
void edt_passes(const std::uint8_t* m, const Vec3i& dims, const Vec3& w, bool feat_zero,
                bool outside, double cap, double* g, Sink&& sink) {
  const int nx = dims.x(), ny = dims.y(), nz = dims.z();
  const std::size_t sx = static_cast<std::size_t>(nx);
  const std::size_t sxy = sx * static_cast<std::size_t>(ny);
  const double w2x = w.x() * w.x(), w2y = w.y() * w.y(), w2z = w.z() * w.z();
  const int nmax = std::max({nx, ny, nz});
  const int Ry = window_radius(w2y, cap), Rz = window_radius(w2z, cap);
  const bool window_y = Ry >= 0 && Ry <= kMaxWindow;
  const bool window_z = Rz >= 0 && Rz <= kMaxWindow;
  Envelope env(nmax);
  std::vector<double> lines_in(static_cast<std::size_t>(kTile) * nmax);
  std::vector<double> lines_out(static_cast<std::size_t>(kTile) * nmax);
  std::vector<double> slice_copy(window_y ? sxy : 0);
  std::vector<int> dist(nx);
  const bool want = !feat_zero;
  // An offset far beyond any grid, so that "no feature" stays recognisable after min().
  const int far = 4 * nmax + 8;

  // Passes x and y of slice k, written to `slice` (sxy values).
  auto xy_passes = [&](int k, double* slice) {
    for (int j = 0; j < ny; ++j) {
      const std::uint8_t* mrow = m + sxy * static_cast<std::size_t>(k) + sx * static_cast<std::size_t>(j);
      double* out = (window_y ? slice_copy.data() : slice) + sx * static_cast<std::size_t>(j);
      int last = outside ? -1 : -far;
      for (int i = 0; i < nx; ++i) {
        if ((mrow[i] != 0) == want) last = i;
        dist[i] = i - last;
      }
      int next = outside ? nx : nx + far;
      for (int i = nx - 1; i >= 0; --i) {
        if ((mrow[i] != 0) == want) next = i;
        const int d = std::min(dist[i], next - i);
        const double dd = static_cast<double>(d);
        const double f = d >= far ? kInf : w2x * (dd * dd);
        out[i] = f <= cap ? f : kInf;
      }
    }
    if (window_y) {
      const double* src = slice_copy.data();
      auto row = [src, sx](int s) { return src + sx * static_cast<std::size_t>(s); };
      for (int j = 0; j < ny; ++j)
        window_min_row(row, ny, j, Ry, w2y, outside, nx, slice + sx * static_cast<std::size_t>(j));
      return;
    }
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
  };

  if (window_z) {
    PROHEART_ASSERT(g == nullptr, "a window pass has no volume output");
    // Pass z as a window over a ring of 2 Rz + 1 slices: no volume-sized scratch.
    const int S = 2 * Rz + 1;
    std::vector<double> ring(static_cast<std::size_t>(S) * sxy);
    std::vector<double> row(sx);
    auto slot = [&](int k) { return ring.data() + sxy * static_cast<std::size_t>(k % S); };
    auto emit = [&](int ko) {
      for (int j = 0; j < ny; ++j) {
        const std::size_t off = sx * static_cast<std::size_t>(j);
        auto zrow = [&](int s) { return slot(s) + off; };
        window_min_row(zrow, nz, ko, Rz, w2z, outside, nx, row.data());
        sink(off + sxy * static_cast<std::size_t>(ko), row.data(), nx);
      }
    };
    for (int k = 0; k < nz; ++k) {
      xy_passes(k, slot(k));
      if (k - Rz >= 0) emit(k - Rz);
    }
    for (int ko = std::max(0, nz - Rz); ko < nz; ++ko) emit(ko);
    return;
  }

  std::unique_ptr<ScratchVolume> scratch;
  if (g == nullptr) {
    scratch = std::make_unique<ScratchVolume>(sxy * static_cast<std::size_t>(nz));
    g = scratch->get();
  }
  for (int k = 0; k < nz; ++k) xy_passes(k, g + sxy * static_cast<std::size_t>(k));
  // Pass z by the lower envelope (a window pass always goes through the ring above).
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
      double tile_row[kTile];
      for (int k = 0; k < nz; ++k) {
        for (int b = 0; b < nb; ++b) tile_row[b] = lines_out[static_cast<std::size_t>(b) * nz + k];
        sink(base + sxy * static_cast<std::size_t>(k), tile_row, nb);
      }
    }
  }
}

Image3<double> squared_edt(const Mask3& mask, bool feat_zero, bool outside) {
  Image3<double> out(mask.geometry(), 0.0);
  if (mask.empty()) return out;
  double* g = out.data();
  edt_passes(mask.data(), mask.dims(), mask.spacing(), feat_zero, outside, kInf, g,
             [g](std::size_t i, const double* d2, int n) { std::copy(d2, d2 + n, g + i); });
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
  std::uint8_t* o = out.data();
  const std::uint8_t a = params.within_value, b = params.beyond_value;
  edt_passes(mask.data(), mask.dims(), mask.spacing(), params.features_are_zero_voxels,
             params.outside_is_feature, r2, nullptr,
             [o, r2, a, b](std::size_t i, const double* __restrict d2, int n) {
               std::uint8_t* __restrict dst = o + i;
               const double r2l = r2;
               const std::uint8_t al = a, bl = b;
               for (int t = 0; t < n; ++t) dst[t] = d2[t] <= r2l ? al : bl;
             });
  return out;
}

}  // namespace proheart
