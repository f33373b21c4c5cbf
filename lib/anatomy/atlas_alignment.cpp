#include "anatomy/atlas_alignment.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "core/error.h"
#include "core/log.h"
#include "core/parallel_for.h"
#include "core/point_grid.h"
#include "surface/marching_cubes.h"
#include "tetmesh/quality.h"

namespace proheart {
namespace {


// Samples of a triangle surface: the triangles' centroids weighted by their areas. (Centroids
// rather than vertices: the corners of a voxel mesh's staircase stick out of the surface it
// stands for, its faces' centres do not — they sit where marching cubes puts the atlas's.)
void surface_samples(const Points& V, const Triangles& F, Points& P, Eigen::VectorXd& w) {
  P.resize(F.rows(), 3);
  w.resize(F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    P.row(f) = ((a + b + c) / 3).transpose();
    w[f] = (b - a).cross(c - a).norm() / 2;
  }
}

struct Moments {
  Vec3 mean = Vec3::Zero();
  Mat3 axes = Mat3::Identity();   // proper rotation, columns by increasing variance
  Vec3 variances = Vec3::Ones();  // increasing
  double volume = 0;
};

Moments moments_of(const std::vector<Vec3>& centres, const std::vector<double>& weights) {
  Moments m;
  double W = 0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    m.mean += weights[i] * centres[i];
    W += weights[i];
  }
  m.mean /= W;
  Mat3 C = Mat3::Zero();
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Vec3 d = centres[i] - m.mean;
    C += weights[i] * d * d.transpose();
  }
  C /= W;
  Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  m.axes = es.eigenvectors();
  if (m.axes.determinant() < 0) m.axes.col(0) *= -1;
  m.variances = es.eigenvalues();
  m.volume = W;
  return m;
}

Mat3 rotation_about(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Vec3::Unit(axis)).toRotationMatrix();
}

// Every k-th point (and its weight times k) so that at most `n` remain: the candidates' screening
// runs on these.
void thin(const Points& P, const Eigen::VectorXd& w, Eigen::Index n, Points& Q, Eigen::VectorXd& v) {
  const Eigen::Index k = std::max<Eigen::Index>(1, (P.rows() + n - 1) / n);
  const Eigen::Index m = (P.rows() + k - 1) / k;
  Q.resize(m, 3);
  v.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    Q.row(i) = P.row(i * k);
    v[i] = w[i * k] * static_cast<double>(k);
  }
}

struct Pairs {
  Points x, y;
  Eigen::VectorXd w, d;
};

}  // namespace

AffineMap AffineMap::inverse() const {
  AffineMap inv;
  inv.A = A.inverse();
  inv.b = -inv.A * b;
  return inv;
}

Mat4 AffineMap::matrix() const {
  Mat4 m = Mat4::Identity();
  m.block<3, 3>(0, 0) = A;
  m.block<3, 1>(0, 3) = b;
  return m;
}

AffineMap AffineMap::from_matrix(const Mat4& m) {
  AffineMap a;
  a.A = m.block<3, 3>(0, 0);
  a.b = m.block<3, 1>(0, 3);
  return a;
}

AlignMethod parse_align_method(const std::string& s, const std::string& field) {
  if (s == "none") return AlignMethod::none;
  if (s == "rigid+scale" || s == "similarity") return AlignMethod::rigid_scale;
  if (s == "affine") return AlignMethod::affine;
  throw InputError("", field, "unknown alignment '" + s + "' (none, rigid+scale, affine)");
}

std::string to_string(AlignMethod m) {
  switch (m) {
    case AlignMethod::none: return "none";
    case AlignMethod::rigid_scale: return "rigid+scale";
    case AlignMethod::affine: return "affine";
  }
  return "?";
}

nlohmann::json AtlasAlignment::to_json() const {
  nlohmann::json m = nlohmann::json::array();
  const Mat4 M = mesh_to_atlas.matrix();
  for (int r = 0; r < 4; ++r) m.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
  return {{"method", to_string(method)}, {"mesh_to_atlas", m},           {"scale", mesh_to_atlas.scale()},
          {"rms_mm", rms_mm},            {"mean_distance_mm", mean_mm}, {"kept_fraction", kept_fraction},
          {"iterations", iterations},    {"candidates", candidates}};
}

AffineMap affine_map_from_json(const nlohmann::json& rows, const std::string& source, const std::string& field) {
  Mat4 m;
  const bool shaped = rows.is_array() && rows.size() == 4 &&
                      std::all_of(rows.begin(), rows.end(), [](const nlohmann::json& r) {
                        return r.is_array() && r.size() == 4 &&
                               std::all_of(r.begin(), r.end(), [](const nlohmann::json& x) { return x.is_number(); });
                      });
  PROHEART_REQUIRE(shaped, source, field, "expected a 4 x 4 array of numbers (the mesh -> atlas matrix)");
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  const AffineMap a = AffineMap::from_matrix(m);
  PROHEART_REQUIRE(a.A.allFinite() && a.b.allFinite() && std::abs(a.A.determinant()) > 1e-12, source, field,
                   "the mesh -> atlas matrix is not finite and invertible");
  return a;
}

AffineMap fit_similarity(const Points& x, const Points& y, const Eigen::VectorXd& w) {
  const double W = w.sum();
  const Vec3 mx = (x.transpose() * w) / W, my = (y.transpose() * w) / W;
  Mat3 S = Mat3::Zero();
  double var_x = 0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const Vec3 dx = x.row(i).transpose() - mx, dy = y.row(i).transpose() - my;
    S += w[i] * dy * dx.transpose();
    var_x += w[i] * dx.squaredNorm();
  }
  S /= W;
  var_x /= W;
  Eigen::JacobiSVD<Mat3> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 sign = Vec3::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) sign[2] = -1;
  const Mat3 R = svd.matrixU() * sign.asDiagonal() * svd.matrixV().transpose();
  const double c = var_x > 0 ? svd.singularValues().dot(sign) / var_x : 1.0;
  AffineMap T;
  T.A = c * R;
  T.b = my - T.A * mx;
  return T;
}

AffineMap fit_affine(const Points& x, const Points& y, const Eigen::VectorXd& w) {
  Eigen::Matrix4d N = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, 3> B = Eigen::Matrix<double, 4, 3>::Zero();
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    Eigen::Vector4d xh;
    xh << x.row(i).transpose(), 1.0;
    N += w[i] * xh * xh.transpose();
    B += w[i] * xh * y.row(i);
  }
  const Eigen::Matrix<double, 4, 3> M = N.ldlt().solve(B);
  AffineMap T;
  T.A = M.topRows<3>().transpose();
  T.b = M.row(3).transpose();
  return T;
}

AtlasAlignment icp_align(const Points& moving, const Eigen::VectorXd& moving_weights, const Points& fixed,
                         const Eigen::VectorXd& fixed_weights, const AffineMap& start, const AlignParams& params) {
  PROHEART_ASSERT(moving.rows() > 3 && fixed.rows() > 3, "icp_align needs point sets");
  const PointGrid fixed_grid(fixed), moving_grid(moving);
  const Eigen::Index nm = moving.rows(), nf = fixed.rows(), n = nm + nf;
  Pairs P;
  P.x.resize(n, 3);
  P.y.resize(n, 3);
  P.w.resize(n);
  P.d.resize(n);
  // Pairs both ways under T: mesh point -> nearest atlas point, atlas point -> nearest mesh
  // point (nearest to T^-1 of it: exact for a similarity, whose distances scale uniformly).
  // Each pair is found on its own (threads: parallel_for), so the pairs do not depend on them.
  auto pair_up = [&](const AffineMap& T) {
    const AffineMap Ti = T.inverse();
    parallel_for(nm, [&](Eigen::Index i) {
      const Vec3 p = moving.row(i).transpose(), tp = T(p);
      const auto hit = fixed_grid.nearest(tp);
      P.x.row(i) = p.transpose();
      P.y.row(i) = fixed.row(hit.index);
      P.w[i] = moving_weights[i];
      P.d[i] = hit.distance;
    });
    parallel_for(nf, [&](Eigen::Index j) {
      const Vec3 q = fixed.row(j).transpose();
      const auto hit = moving_grid.nearest(Ti(q));
      const Vec3 p = moving.row(hit.index).transpose();
      P.x.row(nm + j) = p.transpose();
      P.y.row(nm + j) = q.transpose();
      P.w[nm + j] = fixed_weights[j];
      P.d[nm + j] = (T(p) - q).norm();
    });
  };
  // Trimmed weights: pairs beyond trim_factor x the median distance get weight 0.
  Eigen::VectorXd kept_w(n);
  auto trim = [&](double& rms, double& kept) {
    std::vector<double> d(P.d.data(), P.d.data() + n);
    std::nth_element(d.begin(), d.begin() + n / 2, d.end());
    const double limit = std::max(params.trim_factor * d[static_cast<std::size_t>(n / 2)], 1e-9);
    double s = 0, W = 0, all = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      kept_w[i] = P.d[i] <= limit ? P.w[i] : 0.0;
      s += kept_w[i] * P.d[i] * P.d[i];
      W += kept_w[i];
      all += P.w[i];
    }
    rms = W > 0 ? std::sqrt(s / W) : 0;
    kept = all > 0 ? W / all : 0;
  };

  AtlasAlignment out;
  out.method = params.method;
  AffineMap T = start;
  const bool affine = params.method == AlignMethod::affine;
  // Convergence: the largest move of the moving set's bounding-box corners in one iteration
  // (point-to-point ICP slides slowly along the surfaces, so the RMS alone stalls too early).
  const BBox3 box = bounding_box(moving);
  for (int it = 0; it < params.max_iterations; ++it) {
    pair_up(T);
    double rms = 0, kept = 0;
    trim(rms, kept);
    out.iterations = it + 1;
    const AffineMap next = affine ? fit_affine(P.x, P.y, kept_w) : fit_similarity(P.x, P.y, kept_w);
    double move = 0;
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner(c & 1 ? box.hi.x() : box.lo.x(), c & 2 ? box.hi.y() : box.lo.y(), c & 4 ? box.hi.z() : box.lo.z());
      move = std::max(move, (next(corner) - T(corner)).norm());
    }
    T = next;
    if (move < params.tolerance_mm) break;
  }
  pair_up(T);
  trim(out.rms_mm, out.kept_fraction);
  double s = 0, W = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    s += P.w[i] * P.d[i];
    W += P.w[i];
  }
  out.mean_mm = s / W;
  out.mesh_to_atlas = T;
  return out;
}

AtlasAlignment align_atlas_to_mesh(const TetMesh& mesh, const Mask3& atlas_mask, const AlignParams& params,
                                   const std::string& source) {
  if (params.method == AlignMethod::none) {
    AtlasAlignment a;
    a.method = AlignMethod::none;
    return a;
  }
  // Moments of the two myocardia.
  std::vector<Vec3> c_mesh, c_atlas;
  std::vector<double> w_mesh, w_atlas;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    const Vec3 p0 = mesh.points.row(mesh.tets(t, 0)), p1 = mesh.points.row(mesh.tets(t, 1)),
               p2 = mesh.points.row(mesh.tets(t, 2)), p3 = mesh.points.row(mesh.tets(t, 3));
    c_mesh.push_back(0.25 * (p0 + p1 + p2 + p3));
    w_mesh.push_back(std::abs((p1 - p0).dot((p2 - p0).cross(p3 - p0))) / 6);
  }
  const double voxel = atlas_mask.voxel_volume();
  for (int k = 0; k < atlas_mask.nz(); ++k)
    for (int j = 0; j < atlas_mask.ny(); ++j)
      for (int i = 0; i < atlas_mask.nx(); ++i)
        if (atlas_mask(i, j, k)) {
          c_atlas.push_back(atlas_mask.index_to_world(Vec3(i, j, k)));
          w_atlas.push_back(voxel);
        }
  PROHEART_REQUIRE(!c_atlas.empty(), source, "zones", "the atlas has no myocardium voxel (all zones are 0)");
  PROHEART_REQUIRE(!c_mesh.empty(), "", "mesh", "the mesh has no tetrahedra");
  const Moments mm = moments_of(c_mesh, w_mesh), ma = moments_of(c_atlas, w_atlas);
  const double s0 = std::cbrt(ma.volume / mm.volume);

  // Surfaces.
  Points Pm, Pa;
  Eigen::VectorXd wm, wa;
  surface_samples(mesh.points, boundary_faces(mesh), Pm, wm);
  const TriMesh atlas_surface = marching_cubes(atlas_mask);
  surface_samples(atlas_surface.V, atlas_surface.F, Pa, wa);

  // Candidate starts. Without degeneracy: every proper map of the mesh's inertia axes onto the
  // atlas's (6 permutations x 4 signs: an anisotropic difference of shape can reorder close
  // moments). When two of the mesh's moments are within 15%, only its distinct axis is known:
  // it goes to each atlas axis, either way, turned about itself in 30-degree steps (6 x 12).
  const Vec3& v = mm.variances;
  const int distinct = v[1] < 1.15 * v[0] ? 2 : (v[2] < 1.15 * v[1] ? 0 : -1);
  std::vector<Mat3> starts;
  for (const std::array<int, 3>& perm : {std::array{0, 1, 2}, std::array{0, 2, 1}, std::array{1, 0, 2},
                                         std::array{1, 2, 0}, std::array{2, 0, 1}, std::array{2, 1, 0}})
    for (int signs = 0; signs < 8; ++signs) {
      Mat3 P = Mat3::Zero();
      for (int k = 0; k < 3; ++k) P(perm[static_cast<std::size_t>(k)], k) = (signs >> k) & 1 ? -1 : 1;
      if (P.determinant() < 0) continue;
      if (distinct < 0) {
        starts.push_back(P);
        continue;
      }
      // One representative per image of the distinct axis (the turns cover the rest).
      bool seen = false;
      for (const Mat3& Q : starts) seen = seen || (Q.col(distinct) - P.col(distinct)).norm() < 1e-9;
      if (seen) continue;
      for (int k = 0; k < 12; ++k) starts.push_back(P * rotation_about(distinct, k * kPi / 6));
    }
  // Screening, coarse to fine: a few iterations on ~1000 points of each surface for every
  // start, then the best four refined on ~3000 points; the best of those is refined on all.
  const auto screen = [&](const std::vector<AffineMap>& from, Eigen::Index points, int iterations) {
    Points Pm_few, Pa_few;
    Eigen::VectorXd wm_few, wa_few;
    thin(Pm, wm, points, Pm_few, wm_few);
    thin(Pa, wa, points, Pa_few, wa_few);
    AlignParams quick = params;
    quick.method = AlignMethod::rigid_scale;
    quick.max_iterations = iterations;
    std::vector<std::pair<double, AffineMap>> scored;
    for (const AffineMap& T : from) {
      const AtlasAlignment a = icp_align(Pm_few, wm_few, Pa_few, wa_few, T, quick);
      scored.emplace_back(a.mean_mm, a.mesh_to_atlas);
    }
    std::sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    return scored;
  };
  std::vector<AffineMap> from;
  for (const Mat3& P : starts) {
    AffineMap T;
    T.A = s0 * ma.axes * P * mm.axes.transpose();
    T.b = ma.mean - T.A * mm.mean;
    from.push_back(T);
  }
  const auto coarse = screen(from, 1000, 4);
  std::vector<AffineMap> best_few;
  for (std::size_t k = 0; k < std::min<std::size_t>(4, coarse.size()); ++k) best_few.push_back(coarse[k].second);
  const AffineMap best_start = screen(best_few, 3000, 15).front().second;
  const int candidates = static_cast<int>(starts.size());
  AlignParams rigid = params;
  rigid.method = AlignMethod::rigid_scale;
  AtlasAlignment best = icp_align(Pm, wm, Pa, wa, best_start, rigid);
  if (params.method == AlignMethod::affine) {
    const int it = best.iterations;
    best = icp_align(Pm, wm, Pa, wa, best.mesh_to_atlas, params);
    best.iterations += it;
  }
  best.method = params.method;
  best.candidates = candidates;
  const double scale = best.mesh_to_atlas.scale();
  PROHEART_REQUIRE(scale > 0.2 && scale < 5 && best.mesh_to_atlas.A.allFinite(), source, "alignment",
                   "the atlas alignment degenerated (scale " << scale << ")");
  PROHEART_DEBUG("atlas alignment: " << best.to_json().dump());
  return best;
}

}  // namespace proheart
