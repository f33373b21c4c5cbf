#include "anatomy/lv_axes.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "core/error.h"
#include "core/log.h"

namespace proheart {
namespace {


Vec3 row(const Points& P, int i) { return P.row(i).transpose(); }

// Edges used by exactly one triangle of F (the rim of an open surface).
std::vector<std::pair<int, int>> open_edges(const Triangles& F) {
  std::map<std::pair<int, int>, int> count;
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int e = 0; e < 3; ++e) {
      int a = F(t, e), b = F(t, (e + 1) % 3);
      if (a > b) std::swap(a, b);
      ++count[{a, b}];
    }
  std::vector<std::pair<int, int>> rim;
  for (const auto& [e, n] : count)
    if (n == 1) rim.push_back(e);
  return rim;
}

std::vector<int> vertices_of(const Triangles& F) {
  std::vector<int> v(F.data(), F.data() + F.size());
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// Area-weighted centroid of a triangle set.
Vec3 area_centroid(const Points& P, const Triangles& F, double* total_area = nullptr) {
  Vec3 c = Vec3::Zero();
  double area = 0;
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const Vec3 a = row(P, F(t, 0)), b = row(P, F(t, 1)), d = row(P, F(t, 2));
    const double A = 0.5 * (b - a).cross(d - a).norm();
    c += A * (a + b + d) / 3.0;
    area += A;
  }
  if (total_area) *total_area = area;
  return area > 0 ? Vec3(c / area) : c;
}

}  // namespace

double LvAxes::angle_deg(const Vec3& p) const {
  Vec3 u0;
  if (has_insertions) {
    const Vec3 d = anterior_insertion - base_center;
    u0 = (d - d.dot(axis) * axis).normalized();
  } else {
    // The standard model: the septum spans 120 degrees centred on the RV direction.
    u0 = std::cos(kPi / 3) * rv_direction + std::sin(kPi / 3) * anterior;
  }
  const Vec3 d = p - base_center;
  const Vec3 r = d - d.dot(axis) * axis;
  double deg = std::atan2(u0.cross(r).dot(axis), u0.dot(r)) * 180.0 / kPi;
  if (deg < 0) deg += 360.0;
  return deg >= 360.0 ? 0.0 : deg;
}

LvAxes compute_lv_axes(const Points& P, const SurfaceMap& surfaces, AxisMethod method) {
  const auto lv_it = surfaces.find("lv_endo");
  PROHEART_REQUIRE(lv_it != surfaces.end() && lv_it->second.rows() > 0, "", "lv_endo",
                   "the model has no LV endocardium: no axis can be computed");
  const Triangles& F = lv_it->second;

  // Area second moment of the endocardium: integral over each triangle of x x^T is
  // A/12 (sum_i v_i v_i^T + s s^T), s = v0 + v1 + v2.
  double area = 0;
  const Vec3 c = area_centroid(P, F, &area);
  Mat3 second = Mat3::Zero();
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const Vec3 a = row(P, F(t, 0)) - c, b = row(P, F(t, 1)) - c, d = row(P, F(t, 2)) - c;
    const double A = 0.5 * (b - a).cross(d - a).norm();
    const Vec3 s = a + b + d;
    second += A / 12.0 * (a * a.transpose() + b * b.transpose() + d * d.transpose() + s * s.transpose());
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(second / area);
  LvAxes ax;
  ax.axis = eig.eigenvectors().col(2).normalized();
  ax.inertia_ratio = eig.eigenvalues()(2) / std::max(eig.eigenvalues()(1), 1e-300);
  if (ax.inertia_ratio < 1.2)
    PROHEART_WARN("the LV endocardium is not elongated (principal variance ratio " << ax.inertia_ratio
                                                                                   << "): its long axis is poorly defined");

  const std::vector<int> endo_vertices = vertices_of(F);
  const auto rim = open_edges(F);
  if (!rim.empty()) {
    // The base is the open rim of the cavity.
    Vec3 sum = Vec3::Zero();
    double len = 0;
    for (const auto& [a, b] : rim) {
      const double l = (row(P, a) - row(P, b)).norm();
      sum += 0.5 * l * (row(P, a) + row(P, b));
      len += l;
    }
    ax.base_center = sum / len;
    if ((c - ax.base_center).dot(ax.axis) < 0) ax.axis = -ax.axis;
  } else {
    // A closed cavity: the apex is the end where the cavity narrows.
    double smin = 1e300, smax = -1e300;
    for (int v : endo_vertices) {
      const double s = (row(P, v) - c).dot(ax.axis);
      smin = std::min(smin, s);
      smax = std::max(smax, s);
    }
    double r_lo = 0, r_hi = 0;
    int n_lo = 0, n_hi = 0;
    for (int v : endo_vertices) {
      const Vec3 d = row(P, v) - c;
      const double s = d.dot(ax.axis), r = (d - s * ax.axis).norm();
      if (s < smin + 0.15 * (smax - smin)) r_lo += r, ++n_lo;
      if (s > smax - 0.15 * (smax - smin)) r_hi += r, ++n_hi;
    }
    if (n_lo > 0 && n_hi > 0 && r_lo / n_lo < r_hi / n_hi) {
      ax.axis = -ax.axis;
      std::swap(smin, smax);
      smin = -smin;
      smax = -smax;
    }
    ax.base_center = c + smin * ax.axis;
  }

  // The extreme point along `dir`: the mean of the vertices within 1 mm of the farthest one (a
  // flat or voxelised apex has no single farthest vertex).
  auto farthest = [&](const std::vector<int>& verts, const Vec3& dir) {
    double best = -std::numeric_limits<double>::infinity();
    for (int v : verts) best = std::max(best, (row(P, v) - ax.base_center).dot(dir));
    Vec3 sum = Vec3::Zero();
    int n = 0;
    for (int v : verts)
      if ((row(P, v) - ax.base_center).dot(dir) > best - 1.0) sum += row(P, v), ++n;
    return Vec3(sum / n);
  };
  ax.apex_endo = farthest(endo_vertices, ax.axis);
  if (method == AxisMethod::base_apex) {
    ax.axis = (ax.apex_endo - ax.base_center).normalized();
    ax.apex_endo = farthest(endo_vertices, ax.axis);
  }
  const auto epi_it = surfaces.find("epi");
  ax.apex_epi = (epi_it != surfaces.end() && epi_it->second.rows() > 0)
                    ? farthest(vertices_of(epi_it->second), ax.axis)
                    : ax.apex_endo;
  ax.length_mm = ax.axial(ax.apex_epi);
  ax.endo_length_mm = ax.axial(ax.apex_endo);

  // The anatomical prior (an LV-only model), until the RV says which way the septum is.
  {
    const Vec3 perp = kSeptumPriorRas - kSeptumPriorRas.dot(ax.axis) * ax.axis;
    ax.rv_direction = perp.norm() > 0.1 ? Vec3(perp.normalized()) : ax.axis.unitOrthogonal();
    ax.septum_from_prior = true;
  }
  const auto rv_it = surfaces.find("rv_endo");
  if (rv_it != surfaces.end() && rv_it->second.rows() > 0) {
    const Vec3 d = area_centroid(P, rv_it->second) - ax.base_center;
    const Vec3 perp = d - d.dot(ax.axis) * ax.axis;
    if (perp.norm() > 1e-9) {
      ax.has_rv = true;
      ax.septum_from_prior = false;
      ax.rv_direction = perp.normalized();
    }
  }
  ax.anterior = ax.rv_direction.cross(ax.axis).normalized();

  if (ax.has_rv) {
    // RV insertions: the two angular ends of the RV cavity around the LV axis (where the RV
    // free wall joins the septum), taken at mid level (the middle fifth of the LV cavity's
    // length) as the mean of the RV endocardial nodes in the outermost 3% of angles on each side.
    std::vector<std::pair<double, int>> ang;
    for (int v : vertices_of(rv_it->second)) {
      const Vec3 p = row(P, v);
      const double xi = ax.axial(p) / ax.endo_length_mm;
      if (xi < 0.4 || xi > 0.6) continue;
      const Vec3 d = p - ax.base_center;
      ang.emplace_back(std::atan2(d.dot(ax.anterior), d.dot(ax.rv_direction)), v);
    }
    if (ang.size() >= 20) {
      std::sort(ang.begin(), ang.end());
      const std::size_t tail = std::max<std::size_t>(1, ang.size() * 3 / 100);
      Vec3 inf = Vec3::Zero(), ant = Vec3::Zero();
      for (std::size_t i = 0; i < tail; ++i) {
        inf += row(P, ang[i].second);
        ant += row(P, ang[ang.size() - 1 - i].second);
      }
      ax.has_insertions = ang.back().first > 0 && ang.front().first < 0;
      ax.anterior_insertion = ant / static_cast<double>(tail);
      ax.inferior_insertion = inf / static_cast<double>(tail);
    }
  }
  return ax;
}

}  // namespace proheart
