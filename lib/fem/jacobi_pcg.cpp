#include "fem/jacobi_pcg.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace proheart {

JacobiPcg::JacobiPcg(const SparseMatrix& A, double rel_tol, int max_iterations, const std::string& what)
    : A_(A), rel_tol_(rel_tol), max_iterations_(max_iterations), what_(what) {
  PROHEART_ASSERT(A.rows() == A.cols(), "square matrix expected");
  PROHEART_ASSERT(rel_tol > 0 && max_iterations > 0, "rel_tol > 0 and max_iterations > 0");
  A_.makeCompressed();
  const Eigen::Index n = A_.rows();
  inv_diag_ = A_.diagonal();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(inv_diag_[i] > 0) || !std::isfinite(inv_diag_[i])) {
      std::ostringstream os;
      os << what_ << " is not positive definite: diagonal entry " << i << " is " << inv_diag_[i];
      throw NumericalError(os.str());
    }
    inv_diag_[i] = 1.0 / inv_diag_[i];
  }
  r_.resize(n);
  z_.resize(n);
  p_.resize(n);
  q_.resize(n);
}

int JacobiPcg::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  const Eigen::Index n = A_.rows();
  PROHEART_ASSERT(b.size() == n, "right-hand side of size " << b.size() << ", expected " << n);
  PROHEART_ASSERT(&b != &x, "x must not alias b");
  if (x.size() != n) x = Eigen::VectorXd::Zero(n);
  ++solves_;
  const double bnorm = b.blueNorm();  // no underflow of the squares
  if (!(bnorm >= 1e-290)) {  // 0 (or a solution below 1e-290 in every entry): x = 0
    if (!std::isfinite(bnorm)) {
      std::ostringstream os;
      os << "right-hand side for " << what_ << " is not finite";
      throw NumericalError(os.str());
    }
    x.setZero();
    return 0;
  }
  // Solve for x / |b| with right-hand side b / |b|: a right-hand side of tiny values (the
  // far tails of a diffusing field, 1e-150 and below) would otherwise underflow to subnormal
  // numbers inside the iteration and break it down.
  const double s = 1.0 / bnorm;
  x *= s;
  const double stop2 = rel_tol_ * rel_tol_;
  r_.noalias() = s * b - A_ * x;
  double rr = r_.squaredNorm();
  if (rr <= stop2) {
    x *= bnorm;
    return 0;
  }
  z_ = inv_diag_.cwiseProduct(r_);
  p_ = z_;
  double rz = r_.dot(z_);
  for (int it = 1; it <= max_iterations_; ++it) {
    q_.noalias() = A_ * p_;
    const double pq = p_.dot(q_);
    if (!(pq > 0)) break;
    const double alpha = rz / pq;
    x += alpha * p_;
    r_ -= alpha * q_;
    rr = r_.squaredNorm();
    if (rr <= stop2) {
      x *= bnorm;
      total_ += it;
      return it;
    }
    z_ = inv_diag_.cwiseProduct(r_);
    const double rz_new = r_.dot(z_);
    p_ = z_ + (rz_new / rz) * p_;
    rz = rz_new;
  }
  std::ostringstream os;
  os << "conjugate gradients on " << what_ << " did not converge in " << max_iterations_
     << " iterations (relative residual " << std::sqrt(rr) << ", wanted " << rel_tol_
     << "): the matrix is not positive definite or is badly conditioned (smaller step?)";
  throw NumericalError(os.str());
}

}  // namespace proheart
