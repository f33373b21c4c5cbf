#pragma once
// Jacobi-preconditioned conjugate gradients for the well-conditioned SPD systems of implicit
// diffusion steps, A = M + theta dt K (lumped M): their condition number is about
// 1 + theta dt lambda_max(M^-1 K), a few units for the steps of electrophysiology, so CG
// converges in a handful of iterations from a warm start (the previous solution), each one a
// row-major mat-vec. On a 7.7k-node mesh that is ~0.3 ms per solve against ~1.4 ms for the two
// triangular solves of a CHOLMOD factor (11x fill, memory bound): see scripts/bench/results/ep.md.
// No allocation per solve: the work vectors are held by the solver (so one solver per thread).

#include <string>

#include "fem/p1.h"

namespace proheart {

class JacobiPcg {
 public:
  /// `A`: n by n symmetric positive definite (full storage, any order). Solves stop when
  /// ||b - A x|| <= rel_tol ||b|| (2-norm), or throw NumericalError after max_iterations,
  /// naming `what`. Throws NumericalError for a non-positive diagonal (not SPD).
  explicit JacobiPcg(const SparseMatrix& A, double rel_tol = 1e-9, int max_iterations = 1000,
                     const std::string& what = "matrix");

  /// Solves A x = b starting from the current x (warm start; x must have n entries, or be
  /// empty: then it starts from 0). x must not alias b. Returns the iterations done. The
  /// system is scaled by 1 / |b| inside, so right-hand sides of tiny values (1e-150) converge
  /// like any other; |b| < 1e-290 gives x = 0. A non-finite b is a NumericalError.
  int solve(const Eigen::VectorXd& b, Eigen::VectorXd& x);

  Eigen::Index size() const { return A_.rows(); }
  long total_iterations() const { return total_; }
  long solves() const { return solves_; }

 private:
  SparseMatrixRM A_;
  Eigen::VectorXd inv_diag_, r_, z_, p_, q_;
  double rel_tol_;
  int max_iterations_;
  std::string what_;
  long total_ = 0, solves_ = 0;
};

}  // namespace proheart
