#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <functional>
#include <set>

#include "analysis/motion_analysis.h"
#include "analysis/strain.h"
#include "analysis/surface_distance.h"
#include "core/error.h"
#include "synthetic_lv.h"

namespace proheart {
namespace {

// The prescribed motion of the synthetic LV (apex at -z, base plane z = z_cut; the axis is the
// z line, base -> apex = -z): at frame k, radial scaling r -> (1 - c_k(xi)) r and rotation by
// phi_k(xi) degrees counter-clockwise seen from the apex (right-handed about -z), with
// c_k(xi) = f_k (c_base + (c_apex - c_base) xi), phi_k(xi) = f_k (phi_base + (phi_apex - phi_base) xi),
// xi = (z_cut - z) / (z_cut + c_in) the ED axial coordinate, f_k in [0, 1].
struct Motion {
  double c_base = 0.2, c_apex = 0.2;        // radial contraction fraction
  double phi_base = -5.0, phi_apex = 12.0;  // degrees
  std::vector<double> f = {0.0, 0.3, 0.7, 1.0, 0.6, 0.2};
};

double xi_of(const test::ShellSpec& s, const Vec3& p) { return (s.z_cut - p.z()) / (s.z_cut + s.c_in); }

HeartMotion make_motion(const test::SyntheticLV& lv, const test::ShellSpec& s, const Motion& mo) {
  HeartMotion h;
  h.mesh = lv.mesh;
  h.aha = lv.aha;
  h.surfaces = lv.surfaces;
  const Points& X = lv.mesh.points;
  for (std::size_t k = 0; k < mo.f.size(); ++k) {
    h.times_ms.push_back(100.0 * static_cast<double>(k));
    Points U(X.rows(), 3);
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const Vec3 p = X.row(i).transpose();
      const double xi = xi_of(s, p);
      const double c = mo.f[k] * (mo.c_base + (mo.c_apex - mo.c_base) * xi);
      const double phi = mo.f[k] * (mo.phi_base + (mo.phi_apex - mo.phi_base) * xi);
      Vec3 q(p.x() * (1 - c), p.y() * (1 - c), p.z());
      q = test::rotation(Vec3(0, 0, -1), phi) * q;
      U.row(i) = (q - p).transpose();
    }
    h.displacements.push_back(U);
  }
  return h;
}

// Expected per-level mean of g(xi) over the vertices of F that are off the axis.
std::array<double, 3> level_means(const Points& X, const Triangles& F, const test::ShellSpec& s,
                                  double rmin, const std::function<double(double)>& g) {
  std::set<int> vs;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) vs.insert(F(f, k));
  std::array<double, 3> sum{0, 0, 0}, n{0, 0, 0};
  for (int v : vs) {
    const Vec3 p = X.row(v).transpose();
    if (std::hypot(p.x(), p.y()) < rmin) continue;
    const double xi = xi_of(s, p);
    const int l = xi < 1.0 / 3 ? 0 : (xi < 2.0 / 3 ? 1 : 2);
    sum[static_cast<std::size_t>(l)] += g(xi);
    n[static_cast<std::size_t>(l)] += 1;
  }
  for (int l = 0; l < 3; ++l) sum[static_cast<std::size_t>(l)] /= n[static_cast<std::size_t>(l)];
  return sum;
}

TEST(SyntheticLV, MeshIsConformingAndClosed) {
  test::ShellSpec s;
  const test::SyntheticLV lv = test::make_shell(s);
  // Every boundary face is on lv_endo, epi or base, and their union is a closed surface.
  Eigen::Index nb = 0;
  for (const auto& [n, F] : lv.surfaces) nb += F.rows();
  Triangles all(nb, 3);
  Eigen::Index r = 0;
  for (const auto& [n, F] : lv.surfaces) {
    all.middleRows(r, F.rows()) = F;
    r += F.rows();
  }
  EXPECT_TRUE(cavity_topology(all).loops.empty());
  // Tet volume = volume enclosed by the boundary.
  double vt = 0;
  for (Eigen::Index t = 0; t < lv.mesh.tets.rows(); ++t) {
    Mat3 D;
    for (int q = 0; q < 3; ++q)
      D.col(q) = (lv.mesh.points.row(lv.mesh.tets(t, q + 1)) - lv.mesh.points.row(lv.mesh.tets(t, 0))).transpose();
    EXPECT_GT(D.determinant(), 0);
    vt += D.determinant() / 6;
  }
  EXPECT_NEAR(vt, signed_volume(lv.mesh.points, all), 1e-9 * vt);
}

// EF of a pure radial contraction: an affine map diag(s, s, 1) scales every polyhedral volume
// by s^2 exactly, so EF = 100 (1 - s^2) to round-off.
TEST(MotionAnalysis, EjectionFractionOfRadialContractionIsExact) {
  test::ShellSpec s;
  const test::SyntheticLV lv = test::make_shell(s);
  Motion mo;
  mo.phi_base = mo.phi_apex = 0;
  const MotionAnalysis a = analyse_motion(make_motion(lv, s, mo));
  const double sm = 1 - mo.c_base;
  EXPECT_EQ(a.ed_frame, 0);
  EXPECT_EQ(a.es_frame, 3);
  EXPECT_NEAR(a.lv.ef_percent, 100 * (1 - sm * sm), 1e-9);
  EXPECT_NEAR(a.lv.esv_mm3, sm * sm * a.lv.edv_mm3, 1e-9 * a.lv.edv_mm3);
  EXPECT_NEAR(a.lv.sv_mm3, a.lv.edv_mm3 - a.lv.esv_mm3, 1e-9);
  // The polyhedral EDV approaches the analytic truncated spheroid.
  const double exact = test::truncated_spheroid_volume(s.a_in, s.c_in, s.z_cut);
  EXPECT_NEAR(a.lv.edv_mm3, exact, 0.02 * exact);
  EXPECT_LT(a.lv.edv_mm3, exact);
  // Strain of the homogeneous map diag(s, s, 1): E_rr = E_cc = (s^2 - 1)/2, E_ll = 0, every tet.
  ASSERT_FALSE(a.strain[0].empty());
  for (int c = 0; c < 3; ++c)
    for (const auto& g : a.strain[static_cast<std::size_t>(c)])
      EXPECT_NEAR(g.values[3], c == 2 ? 0.0 : 0.5 * (sm * sm - 1), 1e-12) << c << " " << g.group;
  EXPECT_EQ(a.strain[0][0].group, "global");
  EXPECT_EQ(a.strain[0][0].peak.frame, 3);
  EXPECT_DOUBLE_EQ(a.strain[0][0].peak.time_to_peak_ms, 300.0);
}

// Rotations, twist, torsion and radial contraction of the prescribed motion (contraction and
// rotation linear in the axial coordinate): each point's rotation about the (exact, by symmetry)
// inertia axis is phi(xi) exactly, so the level means equal the means of phi(xi) over the same
// points, to round-off; signs: apex counter-clockwise seen from the apex positive, base negative.
TEST(MotionAnalysis, RotationTwistAndRadialOfPrescribedMotion) {
  test::ShellSpec s;
  const test::SyntheticLV lv = test::make_shell(s);
  Motion mo;
  mo.c_base = 0.10, mo.c_apex = 0.30;
  const MotionAnalysis a = analyse_motion(make_motion(lv, s, mo));
  const double L = s.z_cut + s.c_in;
  EXPECT_NEAR(a.axis.length_mm, L, 1e-9);
  EXPECT_NEAR(a.axis.direction.z(), -1.0, 1e-12);
  const double rmin = 0.05 * L;
  for (const char* surf : {"lv_endo", "epi", "myocardium"}) {
    const LevelCurves* lc = a.level_curves(surf);
    ASSERT_NE(lc, nullptr) << surf;
    Triangles F;
    if (std::string(surf) == "myocardium") {
      F.resize(lv.mesh.tets.rows() * 2, 3);
      for (Eigen::Index t = 0; t < lv.mesh.tets.rows(); ++t) {
        F.row(2 * t) << lv.mesh.tets(t, 0), lv.mesh.tets(t, 1), lv.mesh.tets(t, 2);
        F.row(2 * t + 1) << lv.mesh.tets(t, 1), lv.mesh.tets(t, 2), lv.mesh.tets(t, 3);
      }
    } else {
      F = lv.surfaces.at(surf);
    }
    for (std::size_t k = 0; k < mo.f.size(); ++k) {
      const double fk = mo.f[k];
      const auto rot = level_means(lv.mesh.points, F, s, rmin,
                                   [&](double xi) { return fk * (mo.phi_base + (mo.phi_apex - mo.phi_base) * xi); });
      const auto rad = level_means(lv.mesh.points, F, s, rmin,
                                   [&](double xi) { return 100 * fk * (mo.c_base + (mo.c_apex - mo.c_base) * xi); });
      for (int l = 0; l < 3; ++l) {
        EXPECT_NEAR(lc->rotation_deg[static_cast<std::size_t>(l)][k], rot[static_cast<std::size_t>(l)], 1e-9)
            << surf << " level " << l << " frame " << k;
        EXPECT_NEAR(lc->radial_pct[static_cast<std::size_t>(l)][k], rad[static_cast<std::size_t>(l)], 1e-9);
      }
      EXPECT_NEAR(lc->twist_deg[k], rot[2] - rot[0], 1e-9);
      EXPECT_NEAR(lc->torsion_deg_per_mm[k], (rot[2] - rot[0]) / L, 1e-9);
    }
    // Signs: base turns clockwise (negative), apex counter-clockwise (positive) seen from the apex.
    EXPECT_LT(lc->rotation_deg[0][3], 0);
    EXPECT_GT(lc->rotation_deg[2][3], 0);
    EXPECT_EQ(lc->peak_twist.frame, 3);
    EXPECT_GT(lc->peak_twist.value, 0);
  }
  EXPECT_EQ(a.twist_surface, "epi");
  const nlohmann::json j = to_json(a);
  EXPECT_NEAR(j["summary"]["peak_twist_deg"].get<double>(), a.level_curves("epi")->peak_twist.value, 1e-12);
  EXPECT_NE(j["conventions"]["rotation"].get<std::string>().find("counter-clockwise seen from the apex"),
            std::string::npos);
}

// A homogeneous deformation x = A X + b: F = A in every tet, E = (A^T A - I)/2 exactly.
TEST(Strain, HomogeneousDeformationIsExact) {
  test::ShellSpec s;
  s.n_theta = 8, s.n_v = 4, s.n_layers = 2;
  const test::SyntheticLV lv = test::make_shell(s);
  Mat3 A;
  A << 1.1, 0.2, -0.05, 0.03, 0.9, 0.1, -0.1, 0.15, 1.2;
  const Vec3 b(3, -2, 1);
  const Mat3 E = green_lagrange(A);
  for (Eigen::Index t = 0; t < lv.mesh.tets.rows(); ++t) {
    std::array<Vec3, 4> X, x;
    for (int q = 0; q < 4; ++q) {
      X[static_cast<std::size_t>(q)] = lv.mesh.points.row(lv.mesh.tets(t, q)).transpose();
      x[static_cast<std::size_t>(q)] = A * X[static_cast<std::size_t>(q)] + b;
    }
    const Mat3 F = deformation_gradient(X[0], X[1], X[2], X[3], x[0], x[1], x[2], x[3]);
    EXPECT_LT((F - A).norm(), 1e-12);
    EXPECT_LT((green_lagrange(F) - E).norm(), 1e-12);
  }
  // Through the whole analysis: a stretch diag(s, s, t) in the axis frame gives the analytic
  // radial, circumferential and longitudinal strains in every tet, globally and per segment.
  HeartMotion h;
  h.mesh = lv.mesh;
  h.aha = lv.aha;
  h.surfaces = lv.surfaces;
  const Mat3 S = Vec3(0.85, 0.85, 1.1).asDiagonal();
  h.times_ms = {0, 10};
  h.displacements = {Points::Zero(lv.mesh.points.rows(), 3),
                     lv.mesh.points * S.transpose() - lv.mesh.points};
  // Make the ED frame the larger volume: frame 1 has 0.85^2 * 1.1 < 1.
  const MotionAnalysis a = analyse_motion(h);
  const double err = 0.5 * (0.85 * 0.85 - 1), ell = 0.5 * (1.1 * 1.1 - 1);
  for (int c = 0; c < 3; ++c)
    for (const auto& g : a.strain[static_cast<std::size_t>(c)]) EXPECT_NEAR(g.values[1], c == 2 ? ell : err, 1e-12);
}

// Thickness of a spherical shell (radii r1 < r2): every outer vertex is at distance r2 - r1 from
// the inner sphere, and the inscribed inner polyhedron lies inside that sphere, so the measured
// distance is in [r2 - r1, r2 - r1 + sagitta], the sagitta = r1 - the smallest distance from the
// centre to an inner triangle; it vanishes with refinement.
TEST(Thickness, SphericalShellWithinDiscretisation) {
  const double r1 = 20, r2 = 27;
  double prev_sag = 1e9;
  for (int n : {8, 16, 32}) {
    test::ShellSpec s;
    s.a_in = s.c_in = r1, s.a_out = s.c_out = r2, s.z_cut = 5, s.n_theta = 2 * n, s.n_v = n, s.n_layers = 2;
    const test::SyntheticLV lv = test::make_shell(s);
    double sag = 0;
    const Triangles& endo = lv.surfaces.at("lv_endo");
    for (Eigen::Index f = 0; f < endo.rows(); ++f) {
      const Vec3 q = closest_point_on_triangle(Vec3::Zero(), lv.mesh.points.row(endo(f, 0)).transpose(),
                                               lv.mesh.points.row(endo(f, 1)).transpose(),
                                               lv.mesh.points.row(endo(f, 2)).transpose());
      sag = std::max(sag, r1 - q.norm());
    }
    HeartMotion h;
    h.mesh = lv.mesh;
    h.aha = lv.aha;
    h.surfaces = lv.surfaces;
    h.times_ms = {0, 10};
    h.displacements = {Points::Zero(lv.mesh.points.rows(), 3), -0.1 * lv.mesh.points};  // uniform shrink
    const MotionAnalysis a = analyse_motion(h);
    ASSERT_TRUE(a.thickness_by_aha);
    ASSERT_GE(a.thickness_mm.size(), 16u);
    for (const auto& g : a.thickness_mm) {
      EXPECT_GE(g.values[0], r2 - r1 - 1e-9) << g.group;
      EXPECT_LE(g.values[0], r2 - r1 + sag + 1e-9) << g.group;
      // Uniform scaling by 0.9 scales all distances by 0.9.
      EXPECT_NEAR(g.values[1], 0.9 * g.values[0], 1e-9) << g.group;
    }
    EXPECT_LT(sag, prev_sag / 3.5);
    prev_sag = sag;
    // Without AHA labels: per level, and said so.
    h.aha.clear();
    const MotionAnalysis b = analyse_motion(h);
    EXPECT_FALSE(b.thickness_by_aha);
    ASSERT_EQ(b.thickness_mm.size(), 3u);
    EXPECT_EQ(b.thickness_mm[0].group, "base");
    for (const auto& g : b.thickness_mm) {
      EXPECT_GE(g.values[0], r2 - r1 - 1e-9);
      EXPECT_LE(g.values[0], r2 - r1 + sag + 1e-9);
    }
    EXPECT_FALSE(b.notes.empty());
  }
  EXPECT_LT(prev_sag, 0.05);
}

// Brute force over all triangles for the accelerated distance query.
TEST(Thickness, DistanceQueryMatchesBruteForce) {
  const TriMesh s = test::icosphere(2, 10);
  Points P(s.V.rows() + 50, 3);
  P.topRows(s.V.rows()) = s.V;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-20, 20);
  std::vector<int> q;
  for (int i = 0; i < 50; ++i) {
    P.row(s.V.rows() + i) << u(rng), u(rng), u(rng);
    q.push_back(static_cast<int>(s.V.rows()) + i);
  }
  const auto d = distances_to_surface(P, q, s.F);
  for (std::size_t i = 0; i < q.size(); ++i) {
    double best = 1e300;
    const Vec3 p = P.row(q[i]).transpose();
    for (Eigen::Index f = 0; f < s.F.rows(); ++f) {
      // Dense sampling of the triangle as an independent upper bound...
      const Vec3 a = P.row(s.F(f, 0)).transpose(), b = P.row(s.F(f, 1)).transpose(), c = P.row(s.F(f, 2)).transpose();
      for (int i1 = 0; i1 <= 20; ++i1)
        for (int i2 = 0; i1 + i2 <= 20; ++i2)
          best = std::min(best, (a + (b - a) * i1 / 20.0 + (c - a) * i2 / 20.0 - p).norm());
    }
    // ...which the exact distance never exceeds and approaches within the sampling step.
    EXPECT_LE(d[i], best + 1e-12);
    EXPECT_GT(d[i], best - 0.2);
  }
}

// Frame invariance: a rigid motion of the whole sequence, and a reordering of the nodes (and
// tets, and triangles), leave every measure unchanged.
void expect_same(const MotionAnalysis& a, const MotionAnalysis& b) {
  ASSERT_EQ(a.lv_volume_mm3.size(), b.lv_volume_mm3.size());
  for (std::size_t k = 0; k < a.lv_volume_mm3.size(); ++k)
    EXPECT_NEAR(a.lv_volume_mm3[k], b.lv_volume_mm3[k], 1e-9 * a.lv_volume_mm3[k]);
  EXPECT_EQ(a.ed_frame, b.ed_frame);
  EXPECT_EQ(a.es_frame, b.es_frame);
  EXPECT_NEAR(a.lv.ef_percent, b.lv.ef_percent, 1e-9);
  EXPECT_NEAR(a.axis.length_mm, b.axis.length_mm, 1e-9);
  ASSERT_EQ(a.levels.size(), b.levels.size());
  for (std::size_t s = 0; s < a.levels.size(); ++s) {
    EXPECT_EQ(a.levels[s].point_count, b.levels[s].point_count);
    for (int l = 0; l < 3; ++l)
      for (std::size_t k = 0; k < a.times_ms.size(); ++k) {
        EXPECT_NEAR(a.levels[s].rotation_deg[static_cast<std::size_t>(l)][k], b.levels[s].rotation_deg[static_cast<std::size_t>(l)][k], 1e-9);
        EXPECT_NEAR(a.levels[s].radial_pct[static_cast<std::size_t>(l)][k], b.levels[s].radial_pct[static_cast<std::size_t>(l)][k], 1e-9);
      }
  }
  ASSERT_EQ(a.thickness_mm.size(), b.thickness_mm.size());
  for (std::size_t g = 0; g < a.thickness_mm.size(); ++g)
    for (std::size_t k = 0; k < a.times_ms.size(); ++k)
      EXPECT_NEAR(a.thickness_mm[g].values[k], b.thickness_mm[g].values[k], 1e-9);
  for (int c = 0; c < 3; ++c) {
    ASSERT_EQ(a.strain[static_cast<std::size_t>(c)].size(), b.strain[static_cast<std::size_t>(c)].size());
    for (std::size_t g = 0; g < a.strain[static_cast<std::size_t>(c)].size(); ++g)
      for (std::size_t k = 0; k < a.times_ms.size(); ++k)
        EXPECT_NEAR(a.strain[static_cast<std::size_t>(c)][g].values[k], b.strain[static_cast<std::size_t>(c)][g].values[k], 1e-11);
  }
}

TEST(MotionAnalysis, InvariantUnderRigidMotionAndNodeReordering) {
  test::ShellSpec s;
  s.n_theta = 16, s.n_v = 8, s.n_layers = 2;
  const test::SyntheticLV lv = test::make_shell(s);
  Motion mo;
  mo.c_base = 0.12, mo.c_apex = 0.25;
  const HeartMotion h = make_motion(lv, s, mo);
  const MotionAnalysis ref = analyse_motion(h);

  // Rigid motion of the whole sequence: X' = Q X + b, x' = Q x + b, so u' = Q u.
  HeartMotion r = h;
  const Mat3 Q = test::rotation(Vec3(0.3, -1, 0.5), 71);
  const Eigen::RowVector3d b(120, -45, 300);
  r.mesh.points = (h.mesh.points * Q.transpose()).rowwise() + b;
  for (auto& U : r.displacements) U = U * Q.transpose();
  expect_same(ref, analyse_motion(r));

  // Reordering: node i becomes perm[i]; tets and triangles reversed in order and cycled.
  const auto N = h.mesh.points.rows();
  std::vector<int> perm(static_cast<std::size_t>(N));
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
  HeartMotion p = h;
  for (Eigen::Index i = 0; i < N; ++i) p.mesh.points.row(perm[static_cast<std::size_t>(i)]) = h.mesh.points.row(i);
  for (std::size_t k = 0; k < h.displacements.size(); ++k)
    for (Eigen::Index i = 0; i < N; ++i) p.displacements[k].row(perm[static_cast<std::size_t>(i)]) = h.displacements[k].row(i);
  const auto M = h.mesh.tets.rows();
  for (Eigen::Index t = 0; t < M; ++t) {
    for (int q = 0; q < 4; ++q) p.mesh.tets(M - 1 - t, q) = perm[static_cast<std::size_t>(h.mesh.tets(t, (q + 2) % 4))];
    p.aha[static_cast<std::size_t>(M - 1 - t)] = h.aha[static_cast<std::size_t>(t)];
  }
  // (q+2)%4 is an even permutation of (0,1,2,3): orientation kept.
  for (auto& [name, F] : p.surfaces) {
    const Triangles& G = h.surfaces.at(name);
    for (Eigen::Index f = 0; f < G.rows(); ++f)
      for (int q = 0; q < 3; ++q) F(G.rows() - 1 - f, q) = perm[static_cast<std::size_t>(G(f, (q + 1) % 3))];
  }
  expect_same(ref, analyse_motion(p));
}

TEST(MotionAnalysis, BadInputIsAnInputError) {
  test::ShellSpec s;
  s.n_theta = 8, s.n_v = 4, s.n_layers = 1;
  const test::SyntheticLV lv = test::make_shell(s);
  const HeartMotion good = make_motion(lv, s, Motion{});
  auto expect_error = [](const HeartMotion& h, const std::string& file, const std::string& field) {
    try {
      analyse_motion(h);
      ADD_FAILURE() << "no error for " << field;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file) << e.what();
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  HeartMotion h = good;
  h.model_file = "m.h5";
  h.series_file = "s.h5";
  HeartMotion one = h;
  one.times_ms.resize(1);
  one.displacements.resize(1);
  expect_error(one, "s.h5", "displacement");
  HeartMotion nodes = h;
  nodes.displacements[2] = Points::Zero(h.mesh.points.rows() - 1, 3);
  expect_error(nodes, "s.h5", "displacement[2]");
  HeartMotion nolv = h;
  nolv.surfaces.erase("lv_endo");
  expect_error(nolv, "m.h5", "surfaces/lv_endo");
  HeartMotion flipped = h;
  flipped.surfaces["lv_endo"].col(1).swap(flipped.surfaces["lv_endo"].col(2));
  expect_error(flipped, "m.h5", "surfaces/lv_endo");
  HeartMotion times = h;
  times.times_ms[3] = times.times_ms[2];
  expect_error(times, "s.h5", "times_ms");
  HeartMotion nan = h;
  nan.displacements[1](5, 1) = std::nan("");
  expect_error(nan, "s.h5", "displacement[1]");
}

}  // namespace
}  // namespace proheart
