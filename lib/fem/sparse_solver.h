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
  /// automatic / cholmod: CHOLMOD simplicial LL^T (no BLAS, no threads: the EP systems, whose
  /// factors are thin); cholmod_supernodal: CHOLMOD supernodal LL^T through BLAS (setup.sh
  /// installs Debian's serial OpenBLAS), for the denser factors of 3D elasticity: on the sample
  /// heart's 27k-dof effective matrix it factors in 0.47 s against 1.8 s; simplicial_ldlt:
  /// Eigen's own. Every CHOLMOD mode falls back to SimplicialLDLT if CHOLMOD fails (unless
  /// `cholmod` was asked for explicitly).
  enum class Backend { automatic, cholmod, cholmod_supernodal, simplicial_ldlt };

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
