#include "analysis/cavity_overlap.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace proheart {
namespace {

struct Crossing {
  long column;
  double z;
  int winding;  // +1 entering (face normal down), -1 leaving (normal up)
  bool operator<(const Crossing& o) const { return column != o.column ? column < o.column : z < o.z; }
};

struct Grid {
  double x0 = 0, y0 = 0, h = 1;
  long nx = 0, ny = 0;
};

std::vector<Crossing> crossings(const TriMesh& m, const Grid& g) {
  std::vector<Crossing> out;
  for (Eigen::Index f = 0; f < m.face_count(); ++f) {
    const Vec3 p0 = m.V.row(m.F(f, 0)).transpose(), p1 = m.V.row(m.F(f, 1)).transpose(),
               p2 = m.V.row(m.F(f, 2)).transpose();
    const double a2 = (p1.x() - p0.x()) * (p2.y() - p0.y()) - (p1.y() - p0.y()) * (p2.x() - p0.x());
    if (a2 == 0) continue;  // seen edge-on from the columns: no crossing
    const double xlo = std::min({p0.x(), p1.x(), p2.x()}), xhi = std::max({p0.x(), p1.x(), p2.x()});
    const double ylo = std::min({p0.y(), p1.y(), p2.y()}), yhi = std::max({p0.y(), p1.y(), p2.y()});
    const long i0 = std::max(0L, static_cast<long>(std::ceil((xlo - g.x0) / g.h - 0.5)));
    const long i1 = std::min(g.nx - 1, static_cast<long>(std::floor((xhi - g.x0) / g.h - 0.5)));
    const long j0 = std::max(0L, static_cast<long>(std::ceil((ylo - g.y0) / g.h - 0.5)));
    const long j1 = std::min(g.ny - 1, static_cast<long>(std::floor((yhi - g.y0) / g.h - 0.5)));
    for (long j = j0; j <= j1; ++j) {
      const double y = g.y0 + (static_cast<double>(j) + 0.5) * g.h;
      for (long i = i0; i <= i1; ++i) {
        const double x = g.x0 + (static_cast<double>(i) + 0.5) * g.h;
        const double l0 = ((p1.x() - x) * (p2.y() - y) - (p1.y() - y) * (p2.x() - x)) / a2;
        const double l1 = ((p2.x() - x) * (p0.y() - y) - (p2.y() - y) * (p0.x() - x)) / a2;
        const double l2 = 1 - l0 - l1;
        if (l0 < 0 || l1 < 0 || l2 < 0) continue;
        out.push_back({j * g.nx + i, l0 * p0.z() + l1 * p1.z() + l2 * p2.z(), a2 < 0 ? +1 : -1});
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Intervals (z ranges with positive winding) of one column's sorted crossings [b, e); false if
// the winding does not return to 0.
bool intervals(const std::vector<Crossing>& c, std::size_t b, std::size_t e, std::vector<std::pair<double, double>>& iv) {
  iv.clear();
  int w = 0;
  double start = 0;
  for (std::size_t k = b; k < e; ++k) {
    const int before = w;
    w += c[k].winding;
    if (before <= 0 && w > 0) start = c[k].z;
    if (before > 0 && w <= 0) iv.emplace_back(start, c[k].z);
  }
  return w == 0;
}

double length(const std::vector<std::pair<double, double>>& iv) {
  double s = 0;
  for (const auto& [lo, hi] : iv) s += hi - lo;
  return s;
}

double intersection(const std::vector<std::pair<double, double>>& a, const std::vector<std::pair<double, double>>& b) {
  double s = 0;
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const double lo = std::max(a[i].first, b[j].first), hi = std::min(a[i].second, b[j].second);
    if (hi > lo) s += hi - lo;
    if (a[i].second < b[j].second) ++i;
    else ++j;
  }
  return s;
}

}  // namespace

VolumeOverlap closed_surface_overlap(const TriMesh& a, const TriMesh& b, double h) {
  PROHEART_REQUIRE(h > 0 && std::isfinite(h), "", "grid_mm", "must be > 0, got " << h);
  PROHEART_REQUIRE(a.face_count() > 0 && b.face_count() > 0, "", "surface",
                   "overlap of closed surfaces needs faces on both, got " << a.face_count() << " and "
                                                                          << b.face_count());
  BBox3 box;
  for (const TriMesh* m : {&a, &b})
    for (Eigen::Index v = 0; v < m->V.rows(); ++v) box.add(m->V.row(v).transpose());
  PROHEART_REQUIRE(box.lo.allFinite() && box.hi.allFinite(), "", "surface", "non-finite vertex");
  Grid g;
  g.h = h;
  // Column centres x0 + (i + 1/2) h; the origin offset by an irrational-looking fraction of h.
  g.x0 = box.lo.x() - h * (1 - 0.0137134);
  g.y0 = box.lo.y() - h * (1 - 0.0291387);
  g.nx = static_cast<long>(std::ceil((box.hi.x() - g.x0) / h)) + 1;
  g.ny = static_cast<long>(std::ceil((box.hi.y() - g.y0) / h)) + 1;
  PROHEART_REQUIRE(static_cast<double>(g.nx) * static_cast<double>(g.ny) <= 4e7, "", "grid_mm",
                   g.nx << " x " << g.ny << " columns at " << h << " mm: too many, use a coarser grid");
  const std::vector<Crossing> ca = crossings(a, g), cb = crossings(b, g);
  VolumeOverlap r;
  r.grid_mm = h;
  r.columns = g.nx * g.ny;
  std::vector<std::pair<double, double>> ia, ib;
  double va = 0, vb = 0, vab = 0;
  std::size_t pa = 0, pb = 0;
  while (pa < ca.size() || pb < cb.size()) {
    const long col = std::min(pa < ca.size() ? ca[pa].column : r.columns, pb < cb.size() ? cb[pb].column : r.columns);
    std::size_t ea = pa, eb = pb;
    while (ea < ca.size() && ca[ea].column == col) ++ea;
    while (eb < cb.size() && cb[eb].column == col) ++eb;
    const bool ok = intervals(ca, pa, ea, ia) && intervals(cb, pb, eb, ib);
    if (ok) {
      va += length(ia);
      vb += length(ib);
      vab += intersection(ia, ib);
    } else {
      ++r.open_columns;
    }
    pa = ea;
    pb = eb;
  }
  const double area = h * h;
  r.volume_a_mm3 = va * area;
  r.volume_b_mm3 = vb * area;
  r.intersection_mm3 = vab * area;
  r.dice = va + vb > 0 ? 2 * vab / (va + vb) : 1.0;
  r.jaccard = va + vb - vab > 0 ? vab / (va + vb - vab) : 1.0;
  return r;
}

}  // namespace proheart
