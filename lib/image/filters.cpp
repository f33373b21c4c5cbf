#include "image/filters.h"

#include <Eigen/LU>

#include <cmath>
#include <cstring>
#include <vector>

namespace proheart {
namespace {

/// Sampled Gaussian of `sigma_vox` voxels, cut at ceil(truncate * sigma) and normalised.
/// Returns {1} when the radius is 0.
std::vector<double> gaussian_kernel(double sigma_vox, double truncate) {
  const int radius = static_cast<int>(std::ceil(truncate * sigma_vox));
  if (sigma_vox <= 0 || radius <= 0) return {1.0};
  std::vector<double> k(2 * radius + 1);
  double sum = 0;
  for (int t = -radius; t <= radius; ++t) {
    const double v = std::exp(-0.5 * (t * t) / (sigma_vox * sigma_vox));
    k[t + radius] = v;
    sum += v;
  }
  for (double& v : k) v /= sum;
  return k;
}

/// Convolves `count` neighbouring lines (line c starts at in + c) of length `len` whose
/// elements are `step` apart:  out[c + step * i] = sum_t k[t] * in[c + step * clamp(i + t - R)].
/// The inner loop runs over the contiguous lines, so it vectorises.
template <class T>
void convolve_lines(const T* in, T* out, int len, std::size_t step, int count,
                    const std::vector<T>& k) {
  const int R = static_cast<int>(k.size() / 2);
  for (int i = 0; i < len; ++i) {
    T* o = out + step * static_cast<std::size_t>(i);
    for (int c = 0; c < count; ++c) o[c] = T(0);
    for (int t = -R; t <= R; ++t) {
      const int s = std::clamp(i + t, 0, len - 1);
      const T w = k[t + R];
      const T* src = in + step * static_cast<std::size_t>(s);
      for (int c = 0; c < count; ++c) o[c] += w * src[c];
    }
  }
}

}  // namespace

template <class T>
Image3<T> gaussian_smooth(const Image3<T>& image, const GaussianParams& params) {
  PROHEART_REQUIRE(std::isfinite(params.sigma_mm) && params.sigma_mm >= 0, "", "sigma",
                   "must be a finite standard deviation >= 0 mm, got " << params.sigma_mm);
  PROHEART_REQUIRE(std::isfinite(params.truncate_sigmas) && params.truncate_sigmas >= 1, "",
                   "truncate", "must be >= 1 sigma, got " << params.truncate_sigmas);
  Image3<T> out = image;
  if (image.empty() || params.sigma_mm == 0) return out;
  const Vec3 w = image.spacing();
  const int nx = image.nx(), ny = image.ny(), nz = image.nz();
  const std::size_t sx = static_cast<std::size_t>(nx), sxy = sx * static_cast<std::size_t>(ny);
  std::vector<T> kern[3];
  for (int a = 0; a < 3; ++a) {
    const std::vector<double> kd = gaussian_kernel(params.sigma_mm / w[a], params.truncate_sigmas);
    kern[a].assign(kd.begin(), kd.end());
  }
  // Pass x: one row at a time through a clamped, padded copy.
  if (kern[0].size() > 1) {
    const int R = static_cast<int>(kern[0].size() / 2);
    std::vector<T> row(sx + 2 * static_cast<std::size_t>(R));
    const std::vector<T>& k = kern[0];
    for (std::size_t r = 0; r < static_cast<std::size_t>(ny) * nz; ++r) {
      T* line = out.data() + r * sx;
      for (int i = -R; i < nx + R; ++i) row[i + R] = line[std::clamp(i, 0, nx - 1)];
      for (int i = 0; i < nx; ++i) {
        T acc = 0;
        const T* src = &row[i];
        for (std::size_t t = 0; t < k.size(); ++t) acc += k[t] * src[t];
        line[i] = acc;
      }
    }
  }
  // Pass y: per slice, rows of x are contiguous, so the inner loop runs along x.
  if (kern[1].size() > 1) {
    std::vector<T> slice(sxy);
    for (int kz = 0; kz < nz; ++kz) {
      T* s = out.data() + sxy * static_cast<std::size_t>(kz);
      std::memcpy(slice.data(), s, sxy * sizeof(T));
      convolve_lines(slice.data(), s, ny, sx, nx, kern[1]);
    }
  }
  // Pass z: rows of whole slices; the input is a copy of the volume.
  if (kern[2].size() > 1) {
    const Image3<T> tmp = out;
    for (int j = 0; j < ny; ++j)
      convolve_lines(tmp.data() + sx * static_cast<std::size_t>(j),
                     out.data() + sx * static_cast<std::size_t>(j), nz, sxy, nx, kern[2]);
  }
  return out;
}

template <class T>
Gradient3<T> gradient(const Image3<T>& image) {
  Gradient3<T> g{image.template like<T>(), image.template like<T>(), image.template like<T>()};
  if (image.empty()) return g;
  const Mat3 A = image.affine().template block<3, 3>(0, 0);
  PROHEART_REQUIRE(std::abs(A.determinant()) > 0, "", "affine",
                   "the affine's linear part is singular, no world gradient");
  const Mat3 M = A.inverse().transpose();
  const int n[3] = {image.nx(), image.ny(), image.nz()};
  const std::ptrdiff_t stride[3] = {1, n[0], static_cast<std::ptrdiff_t>(n[0]) * n[1]};
  const T* I = image.data();
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const int c[3] = {i, j, k};
        const std::size_t idx = image.index(i, j, k);
        double d[3];
        for (int a = 0; a < 3; ++a) {
          if (n[a] < 2) {
            d[a] = 0;
          } else if (c[a] == 0) {
            d[a] = double(I[idx + stride[a]]) - double(I[idx]);
          } else if (c[a] == n[a] - 1) {
            d[a] = double(I[idx]) - double(I[idx - stride[a]]);
          } else {
            d[a] = 0.5 * (double(I[idx + stride[a]]) - double(I[idx - stride[a]]));
          }
        }
        g.x[idx] = static_cast<T>(M(0, 0) * d[0] + M(0, 1) * d[1] + M(0, 2) * d[2]);
        g.y[idx] = static_cast<T>(M(1, 0) * d[0] + M(1, 1) * d[1] + M(1, 2) * d[2]);
        g.z[idx] = static_cast<T>(M(2, 0) * d[0] + M(2, 1) * d[1] + M(2, 2) * d[2]);
      }
  return g;
}

template Image3<float> gaussian_smooth<float>(const Image3<float>&, const GaussianParams&);
template Image3<double> gaussian_smooth<double>(const Image3<double>&, const GaussianParams&);
template Gradient3<float> gradient<float>(const Image3<float>&);
template Gradient3<double> gradient<double>(const Image3<double>&);

}  // namespace proheart
