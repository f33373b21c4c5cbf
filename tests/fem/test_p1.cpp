// P1 assembly against truths: volumes, the null space and symmetry of K, exact fluxes of linear
// fields, and the heat equation against its analytic solution with second-order L2 convergence.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "mesh_fixtures.h"
#include "core/error.h"
#include "fem/p1.h"
#include "fem/sparse_solver.h"
#include "fem/spectral_bound.h"
#include "tetmesh/structured.h"

namespace proheart {
namespace {

TetMesh box(int n, double L = 1.0) {
  StructuredBoxParams p;
  p.cells = Vec3i(n, n, n);
  p.spacing = Vec3::Constant(L / n);
  return structured_box(p);
}

using test::constant_fibres;

TEST(Structured, CountsOrientationAndVolume) {
  StructuredBoxParams p;
  p.cells = Vec3i(3, 2, 4);
  p.spacing = Vec3(0.5, 1.5, 0.25);
  p.origin = Vec3(-1, 2, 3);
  const TetMesh m = structured_box(p);
  EXPECT_EQ(m.point_count(), 4 * 3 * 5);
  EXPECT_EQ(m.tet_count(), 6 * 3 * 2 * 4);
  const P1Geometry g = p1_geometry(m);  // throws if any tet is not positive
  double vol = 0;
  for (double v : g.volume) {
    EXPECT_NEAR(v, 0.5 * 1.5 * 0.25 / 6, 1e-14);
    vol += v;
  }
  EXPECT_NEAR(vol, 1.5 * 3 * 1, 1e-12);
  EXPECT_NEAR(m.points(structured_index(p.cells, 3, 2, 4), 0), -1 + 1.5, 1e-14);
  EXPECT_THROW(structured_box(Vec3::Zero(), Vec3(1, 0, 1), 0.1), InputError);
}

TEST(P1, GradientsReproduceLinearFields) {
  const TetMesh m = box(3);
  const P1Geometry g = p1_geometry(m);
  const Vec3 a(0.3, -1.2, 2.5);
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) {
    Vec3 grad = Vec3::Zero();
    for (int i = 0; i < 4; ++i)
      grad += a.dot(m.points.row(m.tets(t, i)).transpose()) * g.grad[t].row(i).transpose();
    EXPECT_LT((grad - a).norm(), 1e-12);
  }
}

TEST(P1, InvertedAndFlatTetsNamed) {
  TetMesh m;
  m.points.resize(5, 3);
  m.points << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0;
  m.tets.resize(2, 4);
  m.tets << 0, 1, 2, 3, 0, 2, 1, 3;  // second inverted
  try {
    p1_geometry(m, "slab.h5");
    FAIL() << "inverted tet accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "tets[1]");
    EXPECT_EQ(e.file(), "slab.h5");
  }
  m.tets.row(1) << 0, 1, 4, 2;  // flat: all in z = 0
  EXPECT_THROW(p1_geometry(m), InputError);
  // A sliver (height 1e-4 of its edges) is accepted and its stiffness raises the spectral bound.
  TetMesh s;
  s.points.resize(4, 3);
  s.points << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, 0.5, 1e-4;
  s.tets.resize(1, 4);
  s.tets << 0, 1, 2, 3;
  const P1Geometry gs = p1_geometry(s);
  Conductivity c;
  const SparseMatrix K = anisotropic_stiffness(s, gs, c);
  const auto b = max_eigenvalue_lumped(K, lumped_mass(s, gs));
  EXPECT_GT(b.power, 1e6);  // ~ 1/h^2 with h the sliver's height
  EXPECT_LE(b.power, b.gershgorin * (1 + 1e-9));
}

TEST(P1, MassSumsToVolume) {
  const TetMesh m = box(4, 2.0);
  const P1Geometry g = p1_geometry(m);
  EXPECT_NEAR(lumped_mass(m, g).sum(), 8.0, 1e-12);
  const SparseMatrix M = consistent_mass(m, g);
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(m.point_count());
  EXPECT_NEAR(one.dot(M * one), 8.0, 1e-12);
  // Consistent mass integrates x*y exactly for linear fields: int_0^2 int_0^2 int_0^2 x y = 8.
  Eigen::VectorXd x = m.points.col(0), y = m.points.col(1);
  EXPECT_NEAR(x.dot(M * y), 8.0, 1e-12);
}

TEST(P1, StiffnessSymmetricNullSpaceAndExactFlux) {
  const TetMesh m = box(4);
  const P1Geometry g = p1_geometry(m);
  Conductivity c;
  c.d0 = 1.7;
  c.r = 0.25;
  const Vec3 f = Vec3(1, 2, -0.5).normalized();
  c.fibres = constant_fibres(m.tet_count(), f);
  const SparseMatrix K = anisotropic_stiffness(m, g, c);
  EXPECT_LT((SparseMatrix(K.transpose()) - K).norm(), 1e-12 * K.norm());
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(m.point_count());
  EXPECT_LT((K * one).lpNorm<Eigen::Infinity>(), 1e-12);
  const Mat3 D = c.d0 * (c.r * Mat3::Identity() + (1 - c.r) * f * f.transpose());
  const Vec3 ga(0.4, -1.0, 0.7), gb(-0.2, 0.3, 1.1);
  const Eigen::VectorXd ua = m.points * ga, ub = m.points * gb;
  // Bilinear form of linear fields = volume * ga . D gb (the flux -D ga is exact on each tet).
  EXPECT_NEAR(ub.dot(K * ua), gb.dot(D * ga), 1e-12);
  // div(D grad u) = 0 for a linear field: K u vanishes at interior nodes.
  const Eigen::VectorXd Ku = K * ua;
  for (Eigen::Index i = 0; i < m.point_count(); ++i) {
    const Vec3 p = m.points.row(i).transpose();
    if ((p.array() > 1e-9).all() && (p.array() < 1 - 1e-9).all()) {
      EXPECT_NEAR(Ku[i], 0, 1e-12);
    }
  }
  // Along-fibre flux is d0, across it d0 r.
  const Vec3 across = f.unitOrthogonal();
  const Eigen::VectorXd uf = m.points * f, ux = m.points * across;
  EXPECT_NEAR(uf.dot(K * uf), c.d0, 1e-12);
  EXPECT_NEAR(ux.dot(K * ux), c.d0 * c.r, 1e-12);
}

TEST(P1, ZeroOrNaNFibreAndBadScaleNamed) {
  const TetMesh m = box(2);
  const P1Geometry g = p1_geometry(m);
  Conductivity c;
  c.r = 0.25;
  c.fibres = constant_fibres(m.tet_count(), Vec3(1, 0, 0));
  c.fibres.row(7).setZero();
  try {
    anisotropic_stiffness(m, g, c, "heart.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "fibres[7]");
    EXPECT_NE(std::string(e.what()).find("heart.h5"), std::string::npos);
  }
  c.fibres.row(7) << std::nan(""), 0, 0;
  EXPECT_THROW(anisotropic_stiffness(m, g, c), InputError);
  c.fibres.row(7) << 1, 0, 0;
  c.tet_scale.assign(static_cast<std::size_t>(m.tet_count()), 1.0);
  c.tet_scale[3] = -1;
  EXPECT_THROW(anisotropic_stiffness(m, g, c), InputError);
  c.tet_scale[3] = 0;  // non-conducting tet: allowed
  EXPECT_NO_THROW(anisotropic_stiffness(m, g, c));
  Conductivity iso;
  iso.r = 0.5;  // anisotropic without fibres
  EXPECT_THROW(anisotropic_stiffness(m, g, iso), InputError);
}

TEST(P1, SpectralBoundOfRegularGrid) {
  const TetMesh m = box(6);
  const P1Geometry g = p1_geometry(m);
  Conductivity c;
  const SparseMatrix K = anisotropic_stiffness(m, g, c);
  const auto b = max_eigenvalue_lumped(K, lumped_mass(m, g), 2000, 1e-8);
  EXPECT_GT(b.power, 0);
  EXPECT_LE(b.power, b.gershgorin * (1 + 1e-9));
  // The estimate is a Rayleigh quotient: check with the eigen-solver's largest eigenvalue
  // of the dense M^{-1/2} K M^{-1/2}.
  const Eigen::VectorXd s = lumped_mass(m, g).array().rsqrt();
  Eigen::MatrixXd A = s.asDiagonal() * Eigen::MatrixXd(K) * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, Eigen::EigenvaluesOnly);
  EXPECT_NEAR(b.power, es.eigenvalues().maxCoeff(), 0.01 * es.eigenvalues().maxCoeff());
}

TEST(SparseSpdSolver, SolvesAndNamesBackend) {
  const TetMesh m = box(5);
  const P1Geometry g = p1_geometry(m);
  Conductivity c;
  const SparseMatrix A = SparseMatrix(consistent_mass(m, g)) + 0.1 * anisotropic_stiffness(m, g, c);
  for (auto be : {SparseSpdSolver::Backend::automatic, SparseSpdSolver::Backend::simplicial_ldlt}) {
    SparseSpdSolver s(A, be);
    Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(A.rows(), -1, 2);
    const Eigen::VectorXd x = s.solve(A * x0);
    EXPECT_LT((x - x0).norm(), 1e-9 * x0.norm());
  }
  EXPECT_EQ(SparseSpdSolver(A).backend_name(), "cholmod");
  // K alone is singular (constants): both backends refuse or the solve is not finite.
  const SparseMatrix K = anisotropic_stiffness(m, g, c);
  SparseMatrix Kneg = -K;
  EXPECT_THROW(SparseSpdSolver(Kneg, SparseSpdSolver::Backend::cholmod), NumericalError);
}

// Heat equation u_t = d div grad u on [0,1]^3 with zero-flux walls:
// u = exp(-3 pi^2 d t) cos(pi x) cos(pi y) cos(pi z). Crank-Nicolson with consistent mass,
// dt proportional to h, so the error is O(h^2) in L2 (computed with 4-point Gauss quadrature).
double heat_error(int n, double* h_out) {
  const TetMesh m = box(n);
  const P1Geometry g = p1_geometry(m);
  Conductivity c;
  c.d0 = 0.5;
  const SparseMatrix K = anisotropic_stiffness(m, g, c);
  const SparseMatrix M = consistent_mass(m, g);
  const double T = 0.04;
  const int steps = 4 * n;
  const double dt = T / steps;
  auto exact = [&](const Vec3& p, double t) {
    return std::exp(-3 * M_PI * M_PI * c.d0 * t) * std::cos(M_PI * p.x()) * std::cos(M_PI * p.y()) *
           std::cos(M_PI * p.z());
  };
  Eigen::VectorXd u(m.point_count());
  for (Eigen::Index i = 0; i < u.size(); ++i) u[i] = exact(m.points.row(i).transpose(), 0);
  // Initial L2 projection would be better; the nodal interpolant is O(h^2) too.
  const SparseMatrix A = M + 0.5 * dt * K, B = M - 0.5 * dt * K;
  SparseSpdSolver solver(A);
  for (int s = 0; s < steps; ++s) u = solver.solve(B * u);
  // L2 error with a degree-2-exact 4-point rule per tet.
  const double alpha = 0.5854101966249685, beta = 0.1381966011250105;
  double err2 = 0;
  for (Eigen::Index t = 0; t < m.tet_count(); ++t)
    for (int q = 0; q < 4; ++q) {
      Eigen::Vector4d w = Eigen::Vector4d::Constant(beta);
      w[q] = alpha;
      Vec3 p = Vec3::Zero();
      double uh = 0;
      for (int a = 0; a < 4; ++a) {
        p += w[a] * m.points.row(m.tets(t, a)).transpose();
        uh += w[a] * u[m.tets(t, a)];
      }
      const double e = uh - exact(p, T);
      err2 += g.volume[t] / 4.0 * e * e;
    }
  *h_out = 1.0 / n;
  return std::sqrt(err2);
}

TEST(P1, HeatEquationSecondOrderInL2) {
  double prev_e = 0, prev_h = 0;
  std::printf("  heat equation, Crank-Nicolson, dt = T/(4n):\n     h        L2 error   rate\n");
  for (int n : {8, 16, 24}) {
    double h;
    const double e = heat_error(n, &h);
    if (prev_e > 0) {
      const double rate = std::log(prev_e / e) / std::log(prev_h / h);
      std::printf("  %8.5f  %10.3e  %5.2f\n", h, e, rate);
      EXPECT_GT(rate, 1.8);
    } else {
      std::printf("  %8.5f  %10.3e\n", h, e);
    }
    prev_e = e;
    prev_h = h;
  }
}

}  // namespace
}  // namespace proheart
