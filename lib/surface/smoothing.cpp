#include "surface/smoothing.h"

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

#include "core/error.h"

namespace proheart {

void taubin_smooth(TriMesh& mesh, const TaubinParams& p) {
  PROHEART_REQUIRE(p.lambda > 0 && p.lambda < 1, "", "lambda", "must be in (0, 1), got " << p.lambda);
  PROHEART_REQUIRE(p.mu < -p.lambda, "", "mu", "must be < -lambda = " << -p.lambda << ", got " << p.mu);
  PROHEART_REQUIRE(p.iterations >= 0, "", "iterations", "must be >= 0, got " << p.iterations);
  const Eigen::Index nv = mesh.V.rows(), nf = mesh.F.rows();
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c)
      PROHEART_REQUIRE(mesh.F(f, c) >= 0 && mesh.F(f, c) < nv, "", "face " + std::to_string(f),
                       "vertex index " << mesh.F(f, c) << " out of range [0, " << nv << ")");
  // Unique neighbours per vertex (CSR) from the face edges.
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve(6 * static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.F(f, c), b = mesh.F(f, (c + 1) % 3);
      pairs.emplace_back(a, b);
      pairs.emplace_back(b, a);
    }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<int> start(nv + 1, 0), nbr(pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    ++start[pairs[i].first + 1];
    nbr[i] = pairs[i].second;
  }
  std::partial_sum(start.begin(), start.end(), start.begin());

  Points next(nv, 3);
  auto step = [&](double factor) {
    for (Eigen::Index v = 0; v < nv; ++v) {
      const int b = start[v], e = start[v + 1];
      if (b == e) {
        next.row(v) = mesh.V.row(v);
        continue;
      }
      Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
      for (int i = b; i < e; ++i) mean += mesh.V.row(nbr[i]);
      mean /= static_cast<double>(e - b);
      next.row(v) = mesh.V.row(v) + factor * (mean - mesh.V.row(v));
    }
    mesh.V.swap(next);
  };
  for (int it = 0; it < p.iterations; ++it) {
    step(p.lambda);
    step(p.mu);
  }
}

}  // namespace proheart
