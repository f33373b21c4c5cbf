#include "image/threshold.h"

#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

namespace proheart {

template <class T>
Mask3 threshold_value(const Image3<T>& image, double t) {
  PROHEART_REQUIRE(!std::isnan(t), "", "value", "threshold must be a number");
  Mask3 out(image.geometry());
  const T* v = image.data();
  std::uint8_t* o = out.data();
  for (std::size_t n = 0; n < image.size(); ++n) o[n] = static_cast<double>(v[n]) >= t ? 1 : 0;
  return out;
}

template <class T>
Mask3 threshold_range(const Image3<T>& image, double lo, double hi) {
  PROHEART_REQUIRE(lo <= hi, "", "range", "expected lo <= hi, got [" << lo << ", " << hi << "]");
  Mask3 out(image.geometry());
  const T* v = image.data();
  std::uint8_t* o = out.data();
  for (std::size_t n = 0; n < image.size(); ++n) {
    const double x = static_cast<double>(v[n]);
    o[n] = (x >= lo && x <= hi) ? 1 : 0;
  }
  return out;
}

template <class T>
OtsuResult threshold_otsu(const Image3<T>& image, const OtsuParams& params) {
  PROHEART_REQUIRE(params.bins >= 2, "", "bins", "Otsu needs at least 2 bins, got " << params.bins);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const T& t : image.voxels()) {
    const double x = static_cast<double>(t);
    if (!std::isfinite(x)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  PROHEART_REQUIRE(lo < hi, "", "voxels",
                   "Otsu needs at least two distinct finite values, the image has "
                       << (lo == hi ? "one" : "none"));
  // Bins: [lo + b * width, lo + (b+1) * width), the last one closed.
  int nb = params.bins;
  double width = (hi - lo) / nb;
  bool per_value = false;
  if constexpr (std::is_integral_v<T>) {
    if (hi - lo + 1 <= params.bins) {
      nb = static_cast<int>(hi - lo + 1);
      width = 1;
      per_value = true;
    }
  }
  std::vector<double> hist(nb, 0.0), sum(nb, 0.0);
  const double inv_width = 1.0 / width;
  for (const T& t : image.voxels()) {
    const double x = static_cast<double>(t);
    if (!std::isfinite(x)) continue;
    int b = per_value ? static_cast<int>(x - lo) : static_cast<int>((x - lo) * inv_width);
    b = std::clamp(b, 0, nb - 1);
    hist[b] += 1;
    sum[b] += x;  // class means from the values themselves, not the bin centres
  }
  double n_total = 0, s_total = 0, ss_total = 0;
  for (int b = 0; b < nb; ++b) {
    n_total += hist[b];
    s_total += sum[b];
  }
  const double mu = s_total / n_total;
  for (const T& t : image.voxels()) {
    const double x = static_cast<double>(t);
    if (std::isfinite(x)) ss_total += (x - mu) * (x - mu);
  }
  // Split after bin b: class 0 = bins [0, b], class 1 = bins (b, nb).
  // A run of consecutive splits with the same criterion (empty bins between the classes) is a
  // plateau: the threshold goes to its middle.
  double best = -1;
  int best_b = 0, best_hi = 0;
  double n0 = 0, s0 = 0;
  for (int b = 0; b + 1 < nb; ++b) {
    n0 += hist[b];
    s0 += sum[b];
    const double n1 = n_total - n0;
    if (n0 == 0 || n1 == 0) continue;
    const double m0 = s0 / n0, m1 = (s_total - s0) / n1;
    const double between = n0 * n1 * (m0 - m1) * (m0 - m1) / (n_total * n_total);
    if (between > best) {
      best = between;
      best_b = best_hi = b;
    } else if (between == best && b == best_hi + 1) {
      best_hi = b;
    }
  }
  OtsuResult r;
  r.threshold = lo + (0.5 * (best_b + best_hi) + 1) * width;
  r.separability = ss_total > 0 ? best * n_total / ss_total : 0;
  r.mask = threshold_value(image, r.threshold);
  return r;
}

std::size_t count_nonzero(const Mask3& mask) {
  std::size_t c = 0;
  for (std::uint8_t v : mask.voxels()) c += v != 0;
  return c;
}

#define PROHEART_THRESHOLD_INSTANTIATE(T)                                          \
  template Mask3 threshold_value<T>(const Image3<T>&, double);                     \
  template Mask3 threshold_range<T>(const Image3<T>&, double, double);             \
  template OtsuResult threshold_otsu<T>(const Image3<T>&, const OtsuParams&);
PROHEART_THRESHOLD_INSTANTIATE(std::uint8_t)
PROHEART_THRESHOLD_INSTANTIATE(std::int16_t)
PROHEART_THRESHOLD_INSTANTIATE(std::uint16_t)
PROHEART_THRESHOLD_INSTANTIATE(std::int32_t)
PROHEART_THRESHOLD_INSTANTIATE(float)
PROHEART_THRESHOLD_INSTANTIATE(double)
#undef PROHEART_THRESHOLD_INSTANTIATE

}  // namespace proheart
