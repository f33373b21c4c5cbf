// SparseSpdSolver: the factor-once SPD solver of the EP, Laplace (LDRB) and mechanics systems.

#include <gtest/gtest.h>

#include "fem/sparse_solver.h"

namespace proheart {
namespace {

SparseMatrix laplacian_1d(Eigen::Index n) {
  std::vector<Eigen::Triplet<double>> t;
  for (Eigen::Index i = 0; i < n; ++i) {
    t.emplace_back(i, i, 2.0);
    if (i > 0) t.emplace_back(i, i - 1, -1.0);
    if (i + 1 < n) t.emplace_back(i, i + 1, -1.0);
  }
  SparseMatrix A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

// Every backend solves the 1D Dirichlet Laplacian to its exact solution (u = x(1-x)/2 for a
// unit load is exact at the nodes of the second-order difference).
TEST(SparseSpdSolver, EveryBackendSolvesTheDiscreteLaplacian) {
  const Eigen::Index n = 50;
  const double h = 1.0 / (n + 1);
  const SparseMatrix A = laplacian_1d(n) / (h * h);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  for (auto backend : {SparseSpdSolver::Backend::automatic, SparseSpdSolver::Backend::cholmod,
                       SparseSpdSolver::Backend::cholmod_supernodal, SparseSpdSolver::Backend::simplicial_ldlt}) {
    const SparseSpdSolver s(A, backend);
    const Eigen::VectorXd x = s.solve(b);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double xi = (i + 1) * h;
      EXPECT_NEAR(x[i], 0.5 * xi * (1 - xi), 1e-12) << s.backend_name() << " node " << i;
    }
  }
}

// No unknowns (a Laplace problem whose nodes are all Dirichlet nodes, as LDRB's on a very
// coarse heart): CHOLMOD refused the empty matrix and the solve dereferenced a null factor
// (mesh-from-image died of SIGSEGV). Now the solution is empty.
TEST(SparseSpdSolver, NoUnknownsIsAnEmptySolution) {
  const SparseSpdSolver s(SparseMatrix(0, 0));
  EXPECT_EQ(s.size(), 0);
  EXPECT_EQ(s.solve(Eigen::VectorXd()).size(), 0);
  Eigen::MatrixXd X;
  s.solve(Eigen::MatrixXd(0, 3), X);
  EXPECT_EQ(X.rows(), 0);
  EXPECT_EQ(X.cols(), 3);
}

}  // namespace
}  // namespace proheart
