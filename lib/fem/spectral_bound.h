#pragma once
// Largest eigenvalue of M^{-1} K (lumped M, symmetric positive semi-definite K): the spectral
// radius that bounds explicit time steps of M du/dt = -K u (forward Euler: dt < 2/lambda,
// RK4: dt < 2.785/lambda).

#include "fem/p1.h"

namespace proheart {

struct SpectralBound {
  double power = 0;       ///< power-iteration estimate (a lower bound that converges from below)
  double gershgorin = 0;  ///< max_i sum_j |K_ij| / m_i: a guaranteed upper bound
  int iterations = 0;     ///< power iterations done
};

/// `K`: n by n stiffness, `lumped_mass`: n positive masses. Power iteration on the symmetric
/// M^{-1/2} K M^{-1/2} from a deterministic start until the estimate changes by < `rel_tol`
/// (relative) or `max_iterations`.
SpectralBound max_eigenvalue_lumped(const SparseMatrix& K, const Eigen::VectorXd& lumped_mass,
                                    int max_iterations = 300, double rel_tol = 1e-4);

}  // namespace proheart
