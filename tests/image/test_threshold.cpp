// Thresholds against their definitions, and Otsu on bimodal images against the analytic optimum
// of the mixture distribution.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "image/threshold.h"

namespace proheart {
namespace {

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
double phi(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI); }

/// Two-Gaussian mixture: weights p, means mu, standard deviations s.
struct Mixture {
  double p[2], mu[2], s[2];
  double cdf(double t) const {
    return p[0] * Phi((t - mu[0]) / s[0]) + p[1] * Phi((t - mu[1]) / s[1]);
  }
  /// E[X; X < t]
  double partial_mean(double t) const {
    double m = 0;
    for (int c = 0; c < 2; ++c) {
      const double z = (t - mu[c]) / s[c];
      m += p[c] * (mu[c] * Phi(z) - s[c] * phi(z));
    }
    return m;
  }
  double mean() const { return p[0] * mu[0] + p[1] * mu[1]; }
  /// Otsu's between-class variance of the continuous distribution, split at t.
  double between(double t) const {
    const double w0 = cdf(t), w1 = 1 - w0;
    const double m0 = partial_mean(t) / w0, m1 = (mean() - partial_mean(t)) / w1;
    return w0 * w1 * (m0 - m1) * (m0 - m1);
  }
  double quantile(double u) const {
    double lo = mu[0] - 10 * s[0], hi = mu[1] + 10 * s[1];
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (cdf(mid) < u ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  double analytic_otsu() const {
    double best = -1, tb = 0;
    for (double t = mu[0]; t <= mu[1]; t += 1e-3)
      if (between(t) > best) {
        best = between(t);
        tb = t;
      }
    return tb;
  }
};

/// An image whose values are the mixture's quantiles at (n + 1/2) / N, shuffled: its
/// histogram is the mixture's up to discretisation, with no sampling noise.
template <class T>
Image3<T> mixture_image(const Mixture& mix, const Vec3i& dims) {
  Image3<T> img(dims, Vec3(1, 1, 1));
  const std::size_t N = img.size();
  std::vector<double> v(N);
  for (std::size_t n = 0; n < N; ++n) v[n] = mix.quantile((n + 0.5) / N);
  std::shuffle(v.begin(), v.end(), std::mt19937(5));
  for (std::size_t n = 0; n < N; ++n)
    img[n] = std::is_integral_v<T> ? static_cast<T>(std::lround(v[n])) : static_cast<T>(v[n]);
  return img;
}

TEST(Otsu, BimodalFloatImageNearAnalyticOptimum) {
  const Mixture mix{{0.3, 0.7}, {60, 140}, {12, 15}};
  const double t_star = mix.analytic_otsu();
  const Image3<float> img = mixture_image<float>(mix, {40, 40, 40});
  const OtsuResult r = threshold_otsu(img);
  float lo = img[0], hi = img[0];
  for (float v : img.voxels()) lo = std::min(lo, v), hi = std::max(hi, v);
  const double bin = (hi - lo) / 256.0;
  // The histogram split can only land on a bin edge: within one bin of the optimum.
  EXPECT_NEAR(r.threshold, t_star, bin) << "analytic " << t_star;
  EXPECT_GT(r.threshold, 60);
  EXPECT_LT(r.threshold, 140);
  EXPECT_GT(r.separability, 0.5);
  EXPECT_LE(r.separability, 1.0);
  for (std::size_t n = 0; n < img.size(); ++n) ASSERT_EQ(r.mask[n], img[n] >= r.threshold ? 1 : 0);
}

TEST(Otsu, IntegerImageUsesOneBinPerValue) {
  const Mixture mix{{0.5, 0.5}, {100, 200}, {10, 10}};
  const Image3<std::int16_t> img = mixture_image<std::int16_t>(mix, {40, 40, 40});
  OtsuParams p;
  p.bins = 1024;  // the range is about 160 values: one bin per value
  const OtsuResult r = threshold_otsu(img, p);
  // Symmetric mixture: the optimum is the midpoint 150. The rounded sample has no value in
  // [143, 158], so every split there ties; the threshold is the middle of that plateau, and
  // the mask the values >= 151.
  EXPECT_NEAR(r.threshold, 150.5, 0.5);
  for (std::size_t n = 0; n < img.size(); ++n) ASSERT_EQ(r.mask[n], img[n] >= 151 ? 1 : 0);
  // The mask holds the upper class: about half the voxels.
  std::size_t on = count_nonzero(r.mask);
  EXPECT_NEAR(static_cast<double>(on) / img.size(), 0.5, 0.01);
}

TEST(Otsu, NaNIgnoredAndDegenerateImagesRejected) {
  Image3<float> img({4, 4, 4}, {1, 1, 1}, 1.0f);
  for (int i = 0; i < 32; ++i) img[i] = 10.0f;
  img[5] = std::nanf("");
  const OtsuResult r = threshold_otsu(img);
  EXPECT_GT(r.threshold, 1.0);
  EXPECT_LE(r.threshold, 10.0);
  EXPECT_EQ(r.mask[5], 0);
  EXPECT_EQ(count_nonzero(r.mask), 31u);
  const Image3<float> flat({4, 4, 4}, {1, 1, 1}, 3.0f);
  try {
    threshold_otsu(flat);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "voxels");
  }
}

TEST(Threshold, ValueAndRangeMatchDefinitions) {
  Image3<std::uint16_t> img({9, 8, 7}, {1, 1, 1});
  std::mt19937 rng(9);
  for (auto& v : img.voxels()) v = static_cast<std::uint16_t>(rng() % 1000);
  const Mask3 a = threshold_value(img, 500.0);
  const Mask3 b = threshold_range(img, 200.0, 300.0);
  for (std::size_t n = 0; n < img.size(); ++n) {
    EXPECT_EQ(a[n], img[n] >= 500 ? 1 : 0);
    EXPECT_EQ(b[n], img[n] >= 200 && img[n] <= 300 ? 1 : 0);
  }
  EXPECT_TRUE(a.geometry().same_grid(img.geometry()));
  EXPECT_THROW(threshold_range(img, 3.0, 2.0), InputError);
  Image3<double> d({2, 2, 2}, {1, 1, 1}, std::nan(""));
  d[0] = 5;
  const Mask3 dn = threshold_value(d, 1.0);
  EXPECT_EQ(count_nonzero(dn), 1u);
}

}  // namespace
}  // namespace proheart
