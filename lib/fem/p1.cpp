#include "fem/p1.h"

#include <cmath>

#include "core/error.h"
#include "core/text.h"

namespace proheart {

P1Geometry p1_geometry(const TetMesh& mesh, const std::string& source, double flat_tolerance) {
  const Eigen::Index n = mesh.point_count(), m = mesh.tet_count();
  P1Geometry g;
  g.volume.resize(static_cast<std::size_t>(m));
  g.grad.resize(static_cast<std::size_t>(m));
  for (Eigen::Index t = 0; t < m; ++t) {
    for (int a = 0; a < 4; ++a)
      PROHEART_REQUIRE(mesh.tets(t, a) >= 0 && mesh.tets(t, a) < n, source,
                       indexed("tets", t), "vertex index " << mesh.tets(t, a)
                                                << " is outside [0, " << n << ")");
    const Vec3 p0 = mesh.points.row(mesh.tets(t, 0)).transpose();
    Mat3 E;  // columns: edges from vertex 0
    for (int a = 0; a < 3; ++a) E.col(a) = mesh.points.row(mesh.tets(t, a + 1)).transpose() - p0;
    const double det = E.determinant();
    double longest = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        longest = std::max(longest, (mesh.points.row(mesh.tets(t, a)) -
                                     mesh.points.row(mesh.tets(t, b))).norm());
    const double vol = det / 6.0;
    PROHEART_REQUIRE(std::isfinite(vol) && vol > 0, source, indexed("tets", t),
                     "tet (" << mesh.tets.row(t) << ") is inverted or flat: signed volume " << vol
                             << " mm^3 (expected > 0, vertices positively oriented)");
    PROHEART_REQUIRE(vol > flat_tolerance * longest * longest * longest, source,
                     indexed("tets", t),
                     "tet (" << mesh.tets.row(t) << ") is flat: volume " << vol
                             << " mm^3 against longest edge " << longest << " mm");
    // grad N_{1..3} = rows of E^{-1}; grad N_0 = -(sum).
    const Mat3 Ei = E.inverse();
    Eigen::Matrix<double, 4, 3> G;
    G.row(1) = Ei.row(0);
    G.row(2) = Ei.row(1);
    G.row(3) = Ei.row(2);
    G.row(0) = -(Ei.row(0) + Ei.row(1) + Ei.row(2));
    g.volume[static_cast<std::size_t>(t)] = vol;
    g.grad[static_cast<std::size_t>(t)] = G;
  }
  return g;
}

Eigen::VectorXd lumped_mass(const TetMesh& mesh, const P1Geometry& geo) {
  Eigen::VectorXd m = Eigen::VectorXd::Zero(mesh.point_count());
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t)
    for (int a = 0; a < 4; ++a) m[mesh.tets(t, a)] += geo.volume[static_cast<std::size_t>(t)] / 4.0;
  return m;
}

SparseMatrix consistent_mass(const TetMesh& mesh, const P1Geometry& geo) {
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<std::size_t>(mesh.tet_count()) * 16);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    const double v = geo.volume[static_cast<std::size_t>(t)];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        trip.emplace_back(mesh.tets(t, a), mesh.tets(t, b), a == b ? v / 10.0 : v / 20.0);
  }
  SparseMatrix M(mesh.point_count(), mesh.point_count());
  M.setFromTriplets(trip.begin(), trip.end());
  M.makeCompressed();
  return M;
}

Mat3 diffusion_tensor(const Conductivity& c, Eigen::Index t) {
  const double s = c.tet_scale.empty() ? 1.0 : c.tet_scale[static_cast<std::size_t>(t)];
  if (c.fibres.rows() == 0) return (s * c.d0 * c.r) * Mat3::Identity();
  const Vec3 f = c.fibres.row(t).transpose();
  return s * c.d0 * (c.r * Mat3::Identity() + (1.0 - c.r) * f * f.transpose());
}

SparseMatrix anisotropic_stiffness(const TetMesh& mesh, const P1Geometry& geo,
                                   const Conductivity& c, const std::string& source) {
  const Eigen::Index m = mesh.tet_count();
  PROHEART_REQUIRE(std::isfinite(c.d0) && c.d0 >= 0, source, "d0", "must be >= 0, got " << c.d0);
  PROHEART_REQUIRE(std::isfinite(c.r) && c.r >= 0 && c.r <= 1, source, "r",
                   "anisotropy ratio must be in [0, 1], got " << c.r);
  PROHEART_REQUIRE(c.fibres.rows() == 0 || c.fibres.rows() == m, source, "fibres",
                   "expected " << m << " rows (one per tet), got " << c.fibres.rows());
  PROHEART_REQUIRE(c.fibres.rows() != 0 || c.r == 1.0, source, "fibres",
                   "anisotropic conductivity (r = " << c.r << ") needs one fibre per tet");
  PROHEART_REQUIRE(c.tet_scale.empty() || static_cast<Eigen::Index>(c.tet_scale.size()) == m,
                   source, "tet_scale", "expected " << m << " values, got " << c.tet_scale.size());
  PROHEART_REQUIRE(static_cast<Eigen::Index>(geo.volume.size()) == m, source, "geometry",
                   "geometry has " << geo.volume.size() << " tets, mesh " << m);
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<std::size_t>(m) * 16);
  for (Eigen::Index t = 0; t < m; ++t) {
    if (c.fibres.rows() != 0) {
      const double len = c.fibres.row(t).norm();
      PROHEART_REQUIRE(std::isfinite(len) && std::abs(len - 1.0) <= 1e-3, source,
                       indexed("fibres", t),
                       "fibre of tet " << t << " (" << c.fibres.row(t)
                                       << ") must be a finite unit vector, |f| = " << len);
    }
    if (!c.tet_scale.empty()) {
      const double s = c.tet_scale[static_cast<std::size_t>(t)];
      PROHEART_REQUIRE(std::isfinite(s) && s >= 0, source, indexed("tet_scale", t),
                       "conductivity multiplier must be finite and >= 0, got " << s);
    }
    const Mat3 D = diffusion_tensor(c, t);
    const auto& G = geo.grad[static_cast<std::size_t>(t)];
    const Eigen::Matrix4d Ke = geo.volume[static_cast<std::size_t>(t)] * (G * D * G.transpose());
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) trip.emplace_back(mesh.tets(t, a), mesh.tets(t, b), Ke(a, b));
  }
  SparseMatrix K(mesh.point_count(), mesh.point_count());
  K.setFromTriplets(trip.begin(), trip.end());
  K.makeCompressed();
  return K;
}

}  // namespace proheart
