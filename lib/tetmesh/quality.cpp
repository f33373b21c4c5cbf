#include "tetmesh/quality.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>

#include "core/error.h"

namespace proheart {
namespace {

// Outward faces of a positively oriented tet (0,1,2,3); face f is opposite vertex f.
constexpr int kFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

}  // namespace

TetQuality tet_quality(const TetMesh& mesh) {
  TetQuality q;
  q.tets = mesh.tet_count();
  q.dihedral_histogram.assign(18, 0);
  if (q.tets == 0) return q;
  q.min_volume_mm3 = std::numeric_limits<double>::infinity();
  q.min_dihedral_deg = 180;
  double sum_ratio = 0, sum_edge = 0;
  Eigen::Index ratio_count = 0;
  for (Eigen::Index t = 0; t < q.tets; ++t) {
    std::array<Vec3, 4> p;
    for (int c = 0; c < 4; ++c) {
      const int v = mesh.tets(t, c);
      PROHEART_REQUIRE(v >= 0 && v < mesh.point_count(), "", "tets",
                       "tet " << t << " indexes point " << v << " of " << mesh.point_count());
      p[c] = mesh.points.row(v).transpose();
    }
    const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0], e3 = p[3] - p[0];
    const double det = e1.dot(e2.cross(e3));
    const double vol = det / 6.0;
    double shortest = std::numeric_limits<double>::infinity(), longest = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const double l = (p[i] - p[j]).norm();
        shortest = std::min(shortest, l);
        longest = std::max(longest, l);
        sum_edge += l;
      }
    q.volume_mm3 += vol;
    q.min_volume_mm3 = std::min(q.min_volume_mm3, vol);
    const bool flat = std::abs(det) <= 1e-12 * longest * longest * longest;
    if (flat) {
      ++q.flat;
      continue;
    }
    if (det < 0) ++q.inverted;
    // Area vectors of the faces, outward for a positive tet (sign does not matter for angles
    // as long as all are consistent).
    std::array<Vec3, 4> n;
    for (int f = 0; f < 4; ++f)
      n[f] = (p[kFace[f][1]] - p[kFace[f][0]]).cross(p[kFace[f][2]] - p[kFace[f][0]]).normalized();
    for (int k = 0; k < 4; ++k)
      for (int l = k + 1; l < 4; ++l) {
        // Interior angle at the edge shared by the faces opposite k and l.
        const double c = std::clamp(-n[k].dot(n[l]), -1.0, 1.0);
        const double a = std::acos(c) * 180.0 / std::numbers::pi;
        q.min_dihedral_deg = std::min(q.min_dihedral_deg, a);
        q.max_dihedral_deg = std::max(q.max_dihedral_deg, a);
        q.dihedral_histogram[std::min(17, static_cast<int>(a / 10.0))]++;
      }
    // Circumcentre x (relative to p0): 2 [e1 e2 e3]^T x = [|e1|^2 |e2|^2 |e3|^2].
    Mat3 A;
    A.row(0) = e1.transpose();
    A.row(1) = e2.transpose();
    A.row(2) = e3.transpose();
    const Vec3 rhs(e1.squaredNorm(), e2.squaredNorm(), e3.squaredNorm());
    const Vec3 x = A.partialPivLu().solve(0.5 * rhs);
    const double ratio = x.norm() / shortest;
    q.max_radius_edge_ratio = std::max(q.max_radius_edge_ratio, ratio);
    sum_ratio += ratio;
    ++ratio_count;
  }
  if (ratio_count == 0) q.min_dihedral_deg = 0;
  q.mean_radius_edge_ratio = ratio_count ? sum_ratio / static_cast<double>(ratio_count) : 0;
  q.mean_edge_mm = sum_edge / (6.0 * static_cast<double>(q.tets));
  return q;
}

nlohmann::json to_json(const TetQuality& q) {
  return nlohmann::json{{"tets", q.tets},
                        {"volume_mm3", q.volume_mm3},
                        {"min_volume_mm3", q.min_volume_mm3},
                        {"min_dihedral_deg", q.min_dihedral_deg},
                        {"max_dihedral_deg", q.max_dihedral_deg},
                        {"max_radius_edge_ratio", q.max_radius_edge_ratio},
                        {"mean_radius_edge_ratio", q.mean_radius_edge_ratio},
                        {"inverted", q.inverted},
                        {"flat", q.flat},
                        {"dihedral_histogram_10deg", q.dihedral_histogram},
                        {"mean_edge_mm", q.mean_edge_mm}};
}

Triangles boundary_faces(const TetMesh& mesh) {
  // Key: sorted vertex triple; value: (count, oriented face of the first tet that had it).
  std::map<std::array<int, 3>, std::pair<int, std::array<int, 3>>> faces;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> tri{mesh.tets(t, kFace[f][0]), mesh.tets(t, kFace[f][1]), mesh.tets(t, kFace[f][2])};
      std::array<int, 3> key = tri;
      std::sort(key.begin(), key.end());
      auto [it, inserted] = faces.try_emplace(key, 0, tri);
      ++it->second.first;
      PROHEART_REQUIRE(it->second.first <= 2, "", "tets",
                       "face (" << key[0] << "," << key[1] << "," << key[2] << ") is shared by more than two tets");
    }
  Eigen::Index n = 0;
  for (const auto& [k, v] : faces) n += v.first == 1;
  Triangles B(n, 3);
  n = 0;
  for (const auto& [k, v] : faces)
    if (v.first == 1) B.row(n++) << v.second[0], v.second[1], v.second[2];
  return B;
}

}  // namespace proheart
