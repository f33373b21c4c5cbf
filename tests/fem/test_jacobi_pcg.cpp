// Jacobi-preconditioned CG against a known solution and against CHOLMOD on M + dt K, the warm
// start, and the errors for a matrix that is not positive definite.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "fem/jacobi_pcg.h"
#include "fem/p1.h"
#include "fem/sparse_solver.h"
#include "tetmesh/structured.h"

namespace proheart {
namespace {

TEST(JacobiPcg, SolvesMPlusDtKLikeCholmodWarmStartHelps) {
  StructuredBoxParams bp;
  bp.cells = Vec3i(12, 10, 6);
  bp.spacing = Vec3(1.0, 1.2, 0.8);
  const TetMesh m = structured_box(bp);
  const P1Geometry g = p1_geometry(m);
  Conductivity c;
  c.d0 = 1.5;
  c.r = 0.25;
  c.fibres.resize(m.tet_count(), 3);
  for (Eigen::Index t = 0; t < m.tet_count(); ++t) c.fibres.row(t) = Vec3(1, 1, 0).normalized().transpose();
  const SparseMatrix K = anisotropic_stiffness(m, g, c);
  const Eigen::VectorXd mass = lumped_mass(m, g);
  SparseMatrix A = 0.2 * K;
  for (Eigen::Index i = 0; i < A.rows(); ++i) A.coeffRef(i, i) += mass[i];
  // Known solution.
  Eigen::VectorXd x0(A.rows());
  for (Eigen::Index i = 0; i < x0.size(); ++i) x0[i] = std::sin(0.7 * m.points(i, 0)) + m.points(i, 2);
  const Eigen::VectorXd b = A * x0;
  JacobiPcg cg(A, 1e-12);
  Eigen::VectorXd x;
  const int cold = cg.solve(b, x);
  EXPECT_LT((x - x0).norm(), 1e-9 * x0.norm());
  const Eigen::VectorXd xc = SparseSpdSolver(A).solve(b);
  EXPECT_LT((x - xc).norm(), 1e-9 * x0.norm());
  // Warm start from a nearby vector (the previous time step's solution) needs fewer iterations.
  Eigen::VectorXd xw = x0 + 1e-3 * Eigen::VectorXd::Ones(x0.size());
  const int warm = cg.solve(b, xw);
  std::printf("  cg: %d iterations from 0, %d from a 1e-3 perturbation\n", cold, warm);
  EXPECT_LT(warm, cold);
  EXPECT_LT((xw - x0).norm(), 1e-9 * x0.norm());
  // A right-hand side of tiny values (the far tail of a diffusing front) converges the same.
  const double tiny = 1e-160;
  Eigen::VectorXd xt = Eigen::VectorXd::Zero(x0.size());
  const int it_tiny = cg.solve(Eigen::VectorXd(tiny * b), xt);
  EXPECT_EQ(it_tiny, cold);
  EXPECT_LT((xt / tiny - x0).norm(), 1e-9 * x0.norm());
  // Not positive definite: a negative diagonal is refused; -A never converges.
  EXPECT_THROW(JacobiPcg(SparseMatrix(-A)), NumericalError);
  SparseMatrix Z = A;
  Z.coeffRef(3, 3) = 0;
  EXPECT_THROW(JacobiPcg(Z, 1e-9, 50, "Z"), NumericalError);
}

}  // namespace
}  // namespace proheart
