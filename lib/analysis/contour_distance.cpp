#include "analysis/contour_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace proheart {
namespace {

double point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double s = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

}  // namespace

PlaneSection section_by_plane(const Points& X, const Triangles& T, const Vec3& point, const Vec3& normal) {
  const Vec3 n = normal.normalized();
  PlaneSection s;
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    Vec3 p[3];
    double d[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = X.row(T(t, k)).transpose();
      d[k] = (p[k] - point).dot(n);
    }
    // Crossing points on the edges whose ends lie on opposite sides (>= 0 is "above").
    Vec3 cut[2];
    int m = 0;
    for (int k = 0; k < 3 && m < 2; ++k) {
      const int k1 = (k + 1) % 3;
      const bool a = d[k] >= 0, b = d[k1] >= 0;
      if (a == b) continue;
      const double w = d[k] / (d[k] - d[k1]);
      cut[m++] = p[k] + w * (p[k1] - p[k]);
    }
    if (m == 2 && (cut[1] - cut[0]).squaredNorm() > 0) {
      s.segments.emplace_back(cut[0], cut[1]);
      s.length_mm += (cut[1] - cut[0]).norm();
    }
  }
  return s;
}

ContourDistance contour_distance(const PlaneSection& model, const std::vector<Vec3>& expert) {
  PROHEART_REQUIRE(expert.size() >= 3, "", "contour", "an expert contour needs at least 3 points, got " << expert.size());
  ContourDistance r;
  const std::size_t ne = expert.size();
  for (std::size_t i = 0; i < ne; ++i) r.expert_length_mm += (expert[(i + 1) % ne] - expert[i]).norm();
  if (model.empty()) return r;
  r.model_present = true;
  r.model_length_mm = model.length_mm;
  // Expert vertices -> the model's segments.
  double sum = 0;
  for (const Vec3& q : expert) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [a, b] : model.segments) best = std::min(best, point_segment_distance(q, a, b));
    sum += best;
    r.hausdorff_mm = std::max(r.hausdorff_mm, best);
  }
  r.expert_to_model_mm = sum / static_cast<double>(ne);
  // Points along the model's segments (every <= 0.5 mm, length-weighted) -> the expert polygon.
  double wsum = 0;
  sum = 0;
  for (const auto& [a, b] : model.segments) {
    const double len = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.5)));
    for (int k = 0; k < n; ++k) {
      const Vec3 q = a + (k + 0.5) / n * (b - a);
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < ne; ++i) best = std::min(best, point_segment_distance(q, expert[i], expert[(i + 1) % ne]));
      sum += best * len / n;
      wsum += len / n;
      r.hausdorff_mm = std::max(r.hausdorff_mm, best);
    }
  }
  r.model_to_expert_mm = wsum > 0 ? sum / wsum : 0.0;
  r.mean_mm = 0.5 * (r.model_to_expert_mm + r.expert_to_model_mm);
  return r;
}

}  // namespace proheart
