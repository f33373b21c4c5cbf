#include "fem/spectral_bound.h"

#include <cmath>

#include "core/error.h"

namespace proheart {

SpectralBound max_eigenvalue_lumped(const SparseMatrix& K, const Eigen::VectorXd& m,
                                    int max_iterations, double rel_tol) {
  const Eigen::Index n = K.rows();
  PROHEART_ASSERT(m.size() == n && (m.array() > 0).all(), "positive lumped mass of size n");
  SpectralBound b;
  Eigen::VectorXd rowabs = Eigen::VectorXd::Zero(n);
  for (Eigen::Index c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) rowabs[it.row()] += std::abs(it.value());
  b.gershgorin = (rowabs.array() / m.array()).maxCoeff();
  if (n == 0) return b;
  const Eigen::VectorXd s = m.array().rsqrt();
  // Start: an alternating-sign, varying vector (rich in high-frequency modes).
  Eigen::VectorXd x(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = ((i % 2) ? 1.0 : -1.0) * (1.0 + 0.37 * std::sin(1.0 + i));
  x.normalize();
  Eigen::VectorXd y(n);
  double lam = 0;
  for (int it = 0; it < max_iterations; ++it) {
    y.noalias() = K * (s.cwiseProduct(x));
    y = s.cwiseProduct(y);
    const double nl = x.dot(y);
    const double ny = y.norm();
    b.iterations = it + 1;
    if (!(ny > 0)) break;
    x = y / ny;
    if (it > 5 && std::abs(nl - lam) <= rel_tol * std::abs(nl)) {
      lam = nl;
      break;
    }
    lam = nl;
  }
  b.power = lam;
  return b;
}

}  // namespace proheart
