#pragma once
// Factor-once solver for sparse symmetric positive definite systems (A = M + dt K, ...):
// CHOLMOD (SuiteSparse, through Eigen's CholmodSupport) when it factors the matrix, else
// Eigen's SimplicialLDLT. CHOLMOD's types stay in the .cpp.

#include <memory>
#include <string>

#include "fem/p1.h"

namespace proheart {

class SparseSpdSolver {
 public:
  enum class Backend { automatic, cholmod, simplicial_ldlt };

  /// Factors the n by n symmetric positive definite `A` (only its lower triangle is read by
  /// CHOLMOD; pass the full matrix). Throws NumericalError if no backend can factor it
  /// (not positive definite), naming `what` (e.g. "M + dt K").
  explicit SparseSpdSolver(const SparseMatrix& A, Backend backend = Backend::automatic,
                           const std::string& what = "matrix");
  ~SparseSpdSolver();
  SparseSpdSolver(const SparseSpdSolver&) = delete;
  SparseSpdSolver& operator=(const SparseSpdSolver&) = delete;

  /// x = A^{-1} b; `b` has n entries. x may alias b.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;
  /// X = A^{-1} B for the n by k right-hand sides B: one pass through the factor for all k
  /// columns (the triangular solves are memory bound, so k columns cost much less than k solves).
  void solve(const Eigen::MatrixXd& B, Eigen::MatrixXd& X) const;

  /// "cholmod" or "simplicial_ldlt": the backend that factored the matrix.
  std::string backend_name() const;
  Eigen::Index size() const { return n_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Eigen::Index n_ = 0;
};

}  // namespace proheart
