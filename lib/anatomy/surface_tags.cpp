#include "anatomy/surface_tags.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <vector>

#include "anatomy/lv_axes.h"
#include "core/error.h"
#include "core/point_grid.h"
#include "tetmesh/quality.h"

namespace proheart {
namespace {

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

// The base direction (unit, out of the heart) and a point at the base's level: a point x lies
// (x - point).dot(dir) above the base (negative: below it, toward the apex).
struct BaseFrame {
  Vec3 dir = Vec3::UnitZ(), point = Vec3::Zero();
  double height(const Vec3& x) const { return (x - point).dot(dir); }
};

// From the LV axes of the surfaces tagged so far: the basal end of the long axis, at the level
// of the most basal triangle.
BaseFrame base_frame_from_axes(const Points& P, const Triangles& B, const FaceFrames& fr, const std::vector<int>& tag) {
  const LvAxes ax = compute_lv_axes(P, collect(B, tag));
  double smin = std::numeric_limits<double>::infinity();
  for (Eigen::Index t = 0; t < B.rows(); ++t) smin = std::min(smin, ax.axial(fr.centroid[t]));
  return {-ax.axis, ax.base_center + smin * ax.axis};
}

// Epicardial triangles that face the base direction within band_mm of the base level become the base.
void tag_base(const Triangles& B, const FaceFrames& fr, std::vector<int>& tag, const BaseFrame& base,
              double angle_deg, double band_mm) {
  const double cos_max = std::cos(angle_deg * kPi / 180.0);
  for (Eigen::Index t = 0; t < B.rows(); ++t)
    if (tag[t] == kEpi && fr.normal[t].dot(base.dir) > cos_max && std::abs(base.height(fr.centroid[t])) < band_mm)
      tag[t] = kBase;
}

// The triangles around vertex v in the order they turn about it (the triangles are
// consistently oriented: the one after (v, b, c) is the one that starts with (v, c)). Empty when
// they do not form one cycle (a non-manifold vertex).
std::vector<Eigen::Index> ordered_fan(const Triangles& B, const std::vector<Eigen::Index>& fan, Eigen::Index v) {
  std::map<Eigen::Index, std::pair<Eigen::Index, Eigen::Index>> after;  // b -> (triangle, c)
  for (Eigen::Index t : fan)
    for (int k = 0; k < 3; ++k)
      if (B(t, k) == v &&
          !after.emplace(B(t, (k + 1) % 3), std::pair<Eigen::Index, Eigen::Index>{t, B(t, (k + 2) % 3)}).second)
        return {};
  std::vector<Eigen::Index> order;
  const Eigen::Index first = after.begin()->first;
  Eigen::Index b = first;
  for (std::size_t n = 0; n < fan.size(); ++n) {
    const auto it = after.find(b);
    if (it == after.end()) return {};
    order.push_back(it->second.first);
    b = it->second.second;
  }
  return b == first ? order : std::vector<Eigen::Index>{};
}

// A wedge: a run of triangles of one tag in a vertex's ordered fan, and its angle at the vertex.
struct Wedge {
  int tag;
  double angle;
  std::vector<Eigen::Index> tris;
};

std::vector<Wedge> wedges_of(const std::vector<Eigen::Index>& order, const std::vector<double>& angle,
                             const std::vector<int>& tag) {
  const std::size_t n = order.size();
  std::size_t s0 = 0;  // start at a change of tag, so that no wedge wraps around
  while (s0 < n && tag[static_cast<std::size_t>(order[s0])] == tag[static_cast<std::size_t>(order[(s0 + n - 1) % n])]) ++s0;
  if (s0 == n) s0 = 0;
  std::vector<Wedge> w;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (s0 + i) % n;
    const int k = tag[static_cast<std::size_t>(order[j])];
    if (w.empty() || w.back().tag != k) w.push_back({k, 0.0, {}});
    w.back().angle += angle[j];
    w.back().tris.push_back(order[j]);
  }
  return w;
}

// The epicardium is one connected surface: an island of epicardial triangles apart from the
// largest at the base (a rim triangle between an endocardium and the basal cap, whose ray left
// through the cavity's opening and which faces the base too steeply to look across the wall,
// and its neighbours; all its triangles within `reach` mm below the base level) takes the tag
// most of its boundary edges share with the triangles around it. Islands away from the base are
// left: on a wall one tet thick (the RV free wall at 3 mm voxels) an epicardial patch among
// rv_endo triangles is epicardium, and giving it the cavity's pressure inverted tets in a beat.
void absorb_epi_islands(const Triangles& B, const FaceFrames& fr, std::vector<int>& tag, const BaseFrame& base,
                        double reach) {
  const Eigen::Index nt = B.rows();
  std::map<std::pair<int, int>, std::vector<Eigen::Index>> edge_tris;
  for (Eigen::Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = B(t, k), b = B(t, (k + 1) % 3);
      edge_tris[{std::min(a, b), std::max(a, b)}].push_back(t);
    }
  std::vector<std::vector<Eigen::Index>> nbr(static_cast<std::size_t>(nt));
  for (const auto& [e, ts] : edge_tris)
    for (Eigen::Index a : ts)
      for (Eigen::Index b : ts)
        if (a != b) nbr[static_cast<std::size_t>(a)].push_back(b);
  std::vector<int> comp(static_cast<std::size_t>(nt), -1);
  std::vector<std::vector<Eigen::Index>> members;
  for (Eigen::Index s = 0; s < nt; ++s) {
    if (tag[s] != kEpi || comp[s] >= 0) continue;
    const int c = static_cast<int>(members.size());
    members.emplace_back();
    std::vector<Eigen::Index> stack{s};
    comp[s] = c;
    while (!stack.empty()) {
      const Eigen::Index t = stack.back();
      stack.pop_back();
      members[c].push_back(t);
      for (Eigen::Index u : nbr[static_cast<std::size_t>(t)])
        if (tag[u] == kEpi && comp[u] < 0) comp[u] = c, stack.push_back(u);
    }
  }
  if (members.size() < 2) return;
  const std::size_t largest = static_cast<std::size_t>(
      std::max_element(members.begin(), members.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); }) -
      members.begin());
  for (std::size_t c = 0; c < members.size(); ++c) {
    if (c == largest) continue;
    if (std::any_of(members[c].begin(), members[c].end(),
                    [&](Eigen::Index t) { return base.height(fr.centroid[t]) < -reach; }))
      continue;
    std::map<int, int> around;
    for (Eigen::Index t : members[c])
      for (Eigen::Index u : nbr[static_cast<std::size_t>(t)])
        if (tag[u] != kEpi) ++around[tag[u]];
    if (around.empty()) continue;  // a closed epicardial surface of its own (a second body)
    const int to = std::max_element(around.begin(), around.end(), [](const auto& a, const auto& b) {
                     return a.second < b.second;
                   })->first;
    for (Eigen::Index t : members[c]) tag[t] = to;
  }
}

// A patch (the triangles of one tag) must have simple boundary loops: a vertex where its
// boundary passes twice (a pinch: two wedges of one tag around the vertex, as the LV
// endocardium's rim can have on a coarse mesh) makes the surface non-manifold, and cavity
// volumes cannot be closed over it. A pinch is undone by retagging the smallest wedge (by its
// angle at the vertex) that either lies between two wedges of one tag (it takes theirs, which
// joins them) or has a tag another wedge also has (it takes its larger neighbour's), until no
// tag has two wedges; repeated until no vertex is pinched. Only a sliver next to a crease line
// (the rim between the endocardium and the base) changes: giving a pinched vertex's whole fan its
// majority tag spread the endocardium across the basal cap, as each retagged fan pinched the
// next vertex, out to the epicardial rim. A non-manifold vertex (its fan not one cycle) still
// takes the majority tag.
void remove_pinches(const Points& P, const Triangles& B, std::vector<int>& tag) {
  const Eigen::Index n_points = P.rows();
  std::vector<std::vector<Eigen::Index>> fan(static_cast<std::size_t>(n_points));
  for (Eigen::Index t = 0; t < B.rows(); ++t)
    for (int k = 0; k < 3; ++k) fan[static_cast<std::size_t>(B(t, k))].push_back(t);
  auto tag_of = [&](Eigen::Index t) -> int& { return tag[static_cast<std::size_t>(t)]; };
  for (int pass = 0; pass < 50; ++pass) {
    int fixed = 0;
    for (Eigen::Index v = 0; v < n_points; ++v) {
      const auto& f = fan[static_cast<std::size_t>(v)];
      if (f.empty()) continue;
      const std::vector<Eigen::Index> order = ordered_fan(B, f, v);
      if (order.empty()) {
        // Non-manifold: count the boundary edges of each tag at v; more than two is a pinch.
        std::map<int, std::vector<int>> sides;
        for (Eigen::Index t : f)
          for (int k = 0; k < 3; ++k)
            if (B(t, k) != v) sides[B(t, k)].push_back(tag_of(t));
        std::map<int, int> boundary_edges;
        for (const auto& [w, tags] : sides)
          if (tags.size() == 2 && tags[0] != tags[1]) ++boundary_edges[tags[0]], ++boundary_edges[tags[1]];
        bool pinched = false;
        for (const auto& [k, n] : boundary_edges) pinched = pinched || n > 2;
        if (!pinched) continue;
        std::map<int, int> count;
        for (Eigen::Index t : f) ++count[tag_of(t)];
        const int major = std::max_element(count.begin(), count.end(), [](const auto& a, const auto& b) {
                            return a.second < b.second;
                          })->first;
        for (Eigen::Index t : f) tag_of(t) = major;
        ++fixed;
        continue;
      }
      std::vector<double> angle(order.size());
      for (std::size_t i = 0; i < order.size(); ++i) {
        const Eigen::Index t = order[i];
        int k = 0;
        while (B(t, k) != v) ++k;
        const Vec3 o = P.row(v), b = P.row(B(t, (k + 1) % 3)), c = P.row(B(t, (k + 2) % 3));
        angle[i] = std::acos(std::clamp((b - o).normalized().dot((c - o).normalized()), -1.0, 1.0));
      }
      bool changed = false;
      for (;;) {
        const std::vector<Wedge> w = wedges_of(order, angle, tag);
        const std::size_t n = w.size();
        std::map<int, int> wedges_per_tag;
        for (const Wedge& x : w) ++wedges_per_tag[x.tag];
        if (n < 2 || static_cast<std::size_t>(wedges_per_tag.size()) == n) break;
        std::size_t best = n;
        int best_tag = 0;
        for (std::size_t i = 0; i < n; ++i) {
          const Wedge &prev = w[(i + n - 1) % n], &next = w[(i + 1) % n];
          int to;
          if (prev.tag == next.tag) to = prev.tag;
          else if (wedges_per_tag[w[i].tag] > 1) to = prev.angle >= next.angle ? prev.tag : next.tag;
          else continue;
          // The base keeps its triangles while another wedge can give way: they face the base
          // direction at its level, a firmer test than a ray's near the rim, and a base wedge
          // that gave way to a cavity put the cavity's tag on the basal cap.
          const auto key = [&](std::size_t j) { return std::pair{w[j].tag == kBase, w[j].angle}; };
          if (best == n || key(i) < key(best)) best = i, best_tag = to;
        }
        if (best == n) break;  // cannot happen: a tag with two wedges makes each a candidate
        for (Eigen::Index t : w[best].tris) tag_of(t) = best_tag;
        changed = true;
      }
      fixed += changed;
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

  // The first cavity or background voxel along a ray from `from` (unit `dir`), within `probe`
  // mm: its tag (kEpi for background, outside the image or nothing found) and where it was met.
  auto look = [&](const Vec3& from, const Vec3& dir, Vec3& met) {
    met = from + probe * dir;
    for (int s = 1; s <= steps; ++s) {
      const Vec3 q = from + (probe * s / steps) * dir;
      const Vec3 ijk = labels.world_to_index(q);
      const int i = static_cast<int>(std::lround(ijk.x())), j = static_cast<int>(std::lround(ijk.y())),
                k = static_cast<int>(std::lround(ijk.z()));
      met = q;
      if (!labels.inside(i, j, k)) return kEpi;  // outside the image: background
      const int l = labels(i, j, k);
      if (l == p.lv_blood_label) return kLv;
      if (l == p.rv_blood_label) return kRv;
      if (l == 0) return kEpi;  // background first: epicardium
    }
    return kEpi;
  };
  std::vector<int> tag(B.rows(), kEpi);
  std::vector<Vec3> met(B.rows());
  for (Eigen::Index t = 0; t < B.rows(); ++t) tag[t] = look(fr.centroid[t], fr.normal[t], met[t]);
  PROHEART_REQUIRE(std::count(tag.begin(), tag.end(), kLv) > 0, "", "lv_endo",
                   "no boundary triangle of the mesh faces the LV cavity label " << p.lv_blood_label);
  const double band = p.base_band_mm > 0 ? p.base_band_mm : std::max(2.0, vmax);
  const double cos_base = std::cos(p.base_angle_deg * kPi / 180.0);
  const BaseFrame base = p.has_base_plane ? BaseFrame{p.base_normal.normalized(), p.base_point_mm}
                                          : base_frame_from_axes(mesh.points, B, fr, tag);
  tag_base(B, fr, tag, base, p.base_angle_deg, band);
  // The cavities are open at the base: a triangle on the rim of an endocardium, where the wall
  // turns from the cavity to the basal cap, faces the cavity and the base at once, and its ray
  // can leave through the opening into the background above the base (it was tagged epi: a ring
  // of epicardium between the endocardium and the base). Where the background was met at the
  // base's level, the triangle looks again across the wall, along its normal without the
  // base direction's part: a rim triangle then meets its cavity, an epicardial one the background.
  for (Eigen::Index t = 0; t < B.rows(); ++t) {
    if (tag[t] != kEpi || base.height(met[t]) < -band || fr.normal[t].dot(base.dir) > cos_base) continue;
    const Vec3 across = fr.normal[t] - fr.normal[t].dot(base.dir) * base.dir;
    if (across.norm() < 1e-3) continue;  // facing straight toward the apex: no across direction
    // From at least one voxel below the base's level: a cut across the voxel grid leaves the
    // cavity's top voxels up to a voxel below it.
    const Vec3 from = fr.centroid[t] - std::max(0.0, base.height(fr.centroid[t]) + vmax) * base.dir;
    Vec3 unused;
    tag[t] = look(from, across.normalized(), unused);
  }
  absorb_epi_islands(B, fr, tag, base, band + 2 * vmax);
  remove_pinches(mesh.points, B, tag);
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
  tag_base(B, fr, tag, base_frame_from_axes(mesh.points, B, fr, tag), p.base_angle_deg, p.base_band_mm);
  remove_pinches(mesh.points, B, tag);
  return collect(B, tag);
}

}  // namespace proheart
