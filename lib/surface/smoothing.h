#pragma once
// Taubin lambda|mu smoothing: low-pass filtering of a surface without the shrinkage of plain
// Laplacian smoothing (G. Taubin, "A signal processing approach to fair surface design", 1995).

#include "surface/tri_mesh.h"

namespace proheart {

/// Parameters of taubin_smooth. Each iteration is a shrinking step with `lambda` > 0 then an
/// inflating step with `mu` < -lambda, both with the uniform (umbrella) Laplacian
/// L(v) = mean(neighbours) - v. The pass-band frequency is k_pb = 1/lambda + 1/mu
/// (0.1 for the defaults); frequencies below it are kept.
struct TaubinParams {
  double lambda = 0.5;   ///< shrinking factor, in (0, 1)
  double mu = -0.53;     ///< inflating factor, < -lambda
  int iterations = 10;   ///< lambda|mu pairs
};

/// Smooths the vertex positions of `mesh` in place (faces unchanged; vertices used by no face
/// stay put). Throws InputError (field "lambda"/"mu"/"iterations") on impossible parameters.
void taubin_smooth(TriMesh& mesh, const TaubinParams& params = {});

}  // namespace proheart
