#include "fem/sparse_solver.h"

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>

#include "core/error.h"
#include "core/log.h"

namespace proheart {

struct SparseSpdSolver::Impl {
  std::unique_ptr<Eigen::CholmodDecomposition<SparseMatrix, Eigen::Lower>> cholmod;
  std::unique_ptr<Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower>> ldlt;
  bool supernodal = false;
};

SparseSpdSolver::SparseSpdSolver(const SparseMatrix& A, Backend backend, const std::string& what)
    : impl_(std::make_unique<Impl>()), n_(A.rows()) {
  PROHEART_ASSERT(A.rows() == A.cols(), "square matrix expected");
  // No unknowns (a Laplace problem whose nodes are all Dirichlet nodes on a very coarse mesh):
  // nothing to factor. CHOLMOD refuses the empty matrix ("invalid xtype") and the solve then
  // dereferenced a null factor (mesh-from-image died of SIGSEGV).
  if (n_ == 0) return;
  if (backend != Backend::simplicial_ldlt) {
    auto c = std::make_unique<Eigen::CholmodDecomposition<SparseMatrix, Eigen::Lower>>();
    // Simplicial LL^T: refuses indefinite matrices, and for the sizes of proheart's meshes
    // (<= ~1e5 nodes) it avoids the supernodal path's BLAS and OpenMP threads, which spin and
    // slow every solve down on a loaded 2-core machine.
    c->setMode(backend == Backend::cholmod_supernodal ? Eigen::CholmodSupernodalLLt : Eigen::CholmodSimplicialLLt);
    c->compute(A);
    if (c->info() == Eigen::Success) {
      impl_->cholmod = std::move(c);
      impl_->supernodal = backend == Backend::cholmod_supernodal;
      return;
    }
    if (backend == Backend::cholmod)
      throw NumericalError("CHOLMOD could not factor " + what + " (not positive definite?)");
    PROHEART_WARN("CHOLMOD could not factor " << what << "; trying SimplicialLDLT");
  }
  auto l = std::make_unique<Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower>>();
  l->compute(A);
  if (l->info() != Eigen::Success)
    throw NumericalError("SimplicialLDLT could not factor " + what + " (not positive definite?)");
  impl_->ldlt = std::move(l);
}

SparseSpdSolver::~SparseSpdSolver() = default;

void SparseSpdSolver::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  PROHEART_ASSERT(b.size() == n_, "right-hand side of size " << b.size() << ", expected " << n_);
  if (n_ == 0) {
    x.resize(0);
    return;
  }
  if (impl_->cholmod)
    x = impl_->cholmod->solve(b);
  else
    x = impl_->ldlt->solve(b);
}

Eigen::VectorXd SparseSpdSolver::solve(const Eigen::VectorXd& b) const {
  Eigen::VectorXd x;
  solve(b, x);
  return x;
}

void SparseSpdSolver::solve(const Eigen::MatrixXd& B, Eigen::MatrixXd& X) const {
  PROHEART_ASSERT(B.rows() == n_, "right-hand sides of " << B.rows() << " rows, expected " << n_);
  if (n_ == 0) {
    X.resize(0, B.cols());
    return;
  }
  if (impl_->cholmod)
    X = impl_->cholmod->solve(B);
  else
    X = impl_->ldlt->solve(B);
}

std::string SparseSpdSolver::backend_name() const {
  if (n_ == 0) return "none (no unknowns)";
  if (!impl_->cholmod) return "simplicial_ldlt";
  return impl_->supernodal ? "cholmod_supernodal" : "cholmod";
}

}  // namespace proheart
