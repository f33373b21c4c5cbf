#include "anatomy/surface_tags.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <vector>

#include "anatomy/lv_axes.h"
#include "core/error.h"
#include "core/point_grid.h"
#include "tetmesh/quality.h"

namespace proheart {
namespace {

constexpr double kPi = 3.14159265358979323846;
enum Tag : int { kEpi = 0, kLv = 1, kRv = 2, kBase = 3 };
const char* kNames[4] = {"epi", "lv_endo", "rv_endo", "base"};

struct FaceFrames {
  std::vector<Vec3> centroid, normal;  // unit outward normals
};

FaceFrames frames_of(const Points& P, const Triangles& B) {
  FaceFrames f;
  f.centroid.resize(B.rows());
  f.normal.resize(B.rows());
  for (Eigen::Index t = 0; t < B.rows(); ++t) {
    const Vec3 a = P.row(B(t, 0)), b = P.row(B(t, 1)), c = P.row(B(t, 2));
    f.centroid[t] = (a + b + c) / 3.0;
    f.normal[t] = (b - a).cross(c - a).normalized();
  }
  return f;
}

SurfaceMap collect(const Triangles& B, const std::vector<int>& tag) {
  SurfaceMap out;
  for (int k = 0; k < 4; ++k) {
    const auto n = std::count(tag.begin(), tag.end(), k);
    if (n == 0) continue;
    Triangles T(n, 3);
    Eigen::Index r = 0;
    for (Eigen::Index t = 0; t < B.rows(); ++t)
      if (tag[t] == k) T.row(r++) = B.row(t);
    out[kNames[k]] = std::move(T);
  }
  return out;
}

// Epicardial triangles that face the base direction at the basal end become the base.
void tag_base(const Points& P, const Triangles& B, const FaceFrames& fr, std::vector<int>& tag,
              double angle_deg, double band_mm) {
  SurfaceMap partial = collect(B, tag);
  const LvAxes ax = compute_lv_axes(P, partial);
  double smin = std::numeric_limits<double>::infinity();
  for (Eigen::Index t = 0; t < B.rows(); ++t) smin = std::min(smin, ax.axial(fr.centroid[t]));
  const double cos_max = std::cos(angle_deg * kPi / 180.0);
  for (Eigen::Index t = 0; t < B.rows(); ++t)
    if (tag[t] == kEpi && fr.normal[t].dot(-ax.axis) > cos_max && ax.axial(fr.centroid[t]) < smin + band_mm)
      tag[t] = kBase;
}

// A patch (the triangles of one tag) must have simple boundary loops: a vertex where its
// boundary passes twice (a pinch: two wedges of the patch touching at one vertex, as the LV
// endocardium's rim can be on a coarse mesh) makes the surface non-manifold, and cavity volumes
// cannot be closed over it. Each pinched vertex's fan takes the tag most of its triangles
// have, which takes the vertex off every boundary; repeated until no pinch is left.
void remove_pinches(const Triangles& B, std::vector<int>& tag, Eigen::Index n_points) {
  std::vector<std::vector<Eigen::Index>> fan(static_cast<std::size_t>(n_points));
  for (Eigen::Index t = 0; t < B.rows(); ++t)
    for (int k = 0; k < 3; ++k) fan[static_cast<std::size_t>(B(t, k))].push_back(t);
  for (int pass = 0; pass < 20; ++pass) {
    int fixed = 0;
    for (Eigen::Index v = 0; v < n_points; ++v) {
      const auto& f = fan[static_cast<std::size_t>(v)];
      if (f.empty()) continue;
      // Edges (v, w) of the fan: the tags of the triangles on both sides.
      std::map<int, std::vector<int>> sides;
      for (Eigen::Index t : f)
        for (int k = 0; k < 3; ++k)
          if (B(t, k) != v) sides[B(t, k)].push_back(tag[static_cast<std::size_t>(t)]);
      std::map<int, int> boundary_edges;  // per tag
      for (const auto& [w, tags] : sides)
        if (tags.size() == 2 && tags[0] != tags[1]) {
          ++boundary_edges[tags[0]];
          ++boundary_edges[tags[1]];
        }
      bool pinched = false;
      for (const auto& [k, n] : boundary_edges) pinched = pinched || n > 2;
      if (!pinched) continue;
      std::map<int, int> count;
      for (Eigen::Index t : f) ++count[tag[static_cast<std::size_t>(t)]];
      const int major = std::max_element(count.begin(), count.end(), [](const auto& a, const auto& b) {
                          return a.second < b.second;
                        })->first;
      for (Eigen::Index t : f) tag[static_cast<std::size_t>(t)] = major;
      ++fixed;
    }
    if (fixed == 0) return;
  }
}

}  // namespace

SurfaceMap tag_surfaces_from_labels(const TetMesh& mesh, const Labels3& labels, const SurfaceTagParams& p) {
  const Triangles B = boundary_faces(mesh);
  const FaceFrames fr = frames_of(mesh.points, B);
  const double vmax = labels.spacing().maxCoeff();
  const double probe = p.probe_mm > 0 ? p.probe_mm : 2.0 * vmax;
  const int steps = std::max(4, static_cast<int>(std::ceil(probe / (0.25 * labels.spacing().minCoeff()))));

  std::vector<int> tag(B.rows(), kEpi);
  for (Eigen::Index t = 0; t < B.rows(); ++t) {
    for (int s = 1; s <= steps; ++s) {
      const Vec3 q = fr.centroid[t] + (probe * s / steps) * fr.normal[t];
      const Vec3 ijk = labels.world_to_index(q);
      const int i = static_cast<int>(std::lround(ijk.x())), j = static_cast<int>(std::lround(ijk.y())),
                k = static_cast<int>(std::lround(ijk.z()));
      if (!labels.inside(i, j, k)) break;  // outside the image: background
      const int l = labels(i, j, k);
      if (l == p.lv_blood_label) { tag[t] = kLv; break; }
      if (l == p.rv_blood_label) { tag[t] = kRv; break; }
      if (l == 0) break;  // background first: epicardium
    }
  }
  PROHEART_REQUIRE(std::count(tag.begin(), tag.end(), kLv) > 0, "", "lv_endo",
                   "no boundary triangle of the mesh faces the LV cavity label " << p.lv_blood_label);
  const double band = p.base_band_mm > 0 ? p.base_band_mm : std::max(2.0, vmax);
  if (p.has_base_plane) {
    const Vec3 n = p.base_normal.normalized();
    const double cos_max = std::cos(p.base_angle_deg * kPi / 180.0);
    for (Eigen::Index t = 0; t < B.rows(); ++t)
      if (tag[t] == kEpi && fr.normal[t].dot(n) > cos_max && std::abs((fr.centroid[t] - p.base_point_mm).dot(n)) < band)
        tag[t] = kBase;
  } else {
    tag_base(mesh.points, B, fr, tag, p.base_angle_deg, band);
  }
  remove_pinches(B, tag, mesh.point_count());
  return collect(B, tag);
}

SurfaceMap tag_surfaces_from_geometry(const TetMesh& mesh, const GeometryTagParams& p) {
  const Triangles B = boundary_faces(mesh);
  const FaceFrames fr = frames_of(mesh.points, B);
  const Eigen::Index nb = B.rows();
  PROHEART_REQUIRE(nb > 0, "", "tets", "the mesh has no boundary");
  Points centroids(nb, 3);
  double mean_edge = 0;
  for (Eigen::Index t = 0; t < nb; ++t) {
    centroids.row(t) = fr.centroid[t].transpose();
    mean_edge += (mesh.points.row(B(t, 0)) - mesh.points.row(B(t, 1))).norm();
  }
  mean_edge /= static_cast<double>(nb);
  const PointGrid grid(centroids);

  // March along five rays around the outward normal (the normal and four tilted by 30 degrees):
  // meeting a boundary triangle that faces back at us means the ray crossed a cavity. A
  // triangle is endocardial when most of its rays do; the tilted rays catch the cavity walls
  // where the straight one escapes through the open base.
  std::vector<char> endo(nb, 0);
  const double step = 0.5 * mean_edge;
  const double tilt = 30.0 * kPi / 180.0;
  for (Eigen::Index t = 0; t < nb; ++t) {
    const Vec3 n = fr.normal[t], u = n.unitOrthogonal(), v = n.cross(u);
    const Vec3 dirs[5] = {n,
                          std::cos(tilt) * n + std::sin(tilt) * u, std::cos(tilt) * n - std::sin(tilt) * u,
                          std::cos(tilt) * n + std::sin(tilt) * v, std::cos(tilt) * n - std::sin(tilt) * v};
    int hits = 0;
    for (const Vec3& dir : dirs) {
      for (double d = 2 * mean_edge; d <= p.max_cavity_width_mm; d += step) {
        const auto hit = grid.nearest_within(fr.centroid[t] + d * dir, 0.75 * mean_edge);
        if (hit.index >= 0 && fr.normal[hit.index].dot(dir) < 0) {
          ++hits;
          break;
        }
      }
    }
    endo[t] = hits >= 3;
  }

  // Connected components of the endocardial triangles (sharing an edge).
  std::vector<int> comp(nb, -1);
  std::map<std::pair<int, int>, std::vector<Eigen::Index>> edge_faces;
  for (Eigen::Index t = 0; t < nb; ++t)
    if (endo[t])
      for (int e = 0; e < 3; ++e) edge_faces[std::minmax(B(t, e), B(t, (e + 1) % 3))].push_back(t);
  int ncomp = 0;
  for (Eigen::Index s = 0; s < nb; ++s) {
    if (!endo[s] || comp[s] >= 0) continue;
    std::vector<Eigen::Index> stack{s};
    comp[s] = ncomp;
    while (!stack.empty()) {
      const Eigen::Index t = stack.back();
      stack.pop_back();
      for (int e = 0; e < 3; ++e)
        for (Eigen::Index u : edge_faces[std::minmax(B(t, e), B(t, (e + 1) % 3))])
          if (comp[u] < 0) comp[u] = ncomp, stack.push_back(u);
    }
    ++ncomp;
  }
  PROHEART_REQUIRE(ncomp > 0, "", "tets", "no cavity found: no boundary part of the mesh looks at the mesh across empty space");

  // Keep the two largest cavities (by area); the LV is the one with the thicker wall.
  std::vector<double> area(ncomp, 0);
  for (Eigen::Index t = 0; t < nb; ++t)
    if (comp[t] >= 0) {
      const Vec3 a = mesh.points.row(B(t, 0)), b = mesh.points.row(B(t, 1)), c = mesh.points.row(B(t, 2));
      area[comp[t]] += 0.5 * (b - a).cross(c - a).norm();
    }
  std::vector<int> order(ncomp);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return area[a] > area[b]; });
  const int keep = std::min(ncomp, 2);
  std::vector<double> wall(keep, 0);
  for (int k = 0; k < keep; ++k) {
    // Median distance from this cavity's triangles to the nearest triangle outside it.
    std::vector<Eigen::Index> others;
    for (Eigen::Index t = 0; t < nb; ++t)
      if (comp[t] != order[k]) others.push_back(t);
    Points oc(static_cast<Eigen::Index>(others.size()), 3);
    for (std::size_t i = 0; i < others.size(); ++i) oc.row(static_cast<Eigen::Index>(i)) = centroids.row(others[i]);
    const PointGrid og(oc);
    std::vector<double> d;
    for (Eigen::Index t = 0; t < nb; ++t)
      if (comp[t] == order[k]) d.push_back(og.nearest(fr.centroid[t]).distance);
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    wall[k] = d[d.size() / 2];
  }
  const int lv_comp = (keep == 2 && wall[1] > wall[0]) ? order[1] : order[0];
  const int rv_comp = keep == 2 ? (lv_comp == order[0] ? order[1] : order[0]) : -1;

  std::vector<int> tag(nb, kEpi);
  for (Eigen::Index t = 0; t < nb; ++t) {
    if (comp[t] == lv_comp) tag[t] = kLv;
    else if (comp[t] >= 0 && comp[t] == rv_comp) tag[t] = kRv;
  }
  tag_base(mesh.points, B, fr, tag, p.base_angle_deg, p.base_band_mm);
  remove_pinches(B, tag, mesh.point_count());
  return collect(B, tag);
}

}  // namespace proheart
