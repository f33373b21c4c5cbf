// Fibres from a vector image (fibres.h: map_vector_fibres, vector_support).

#include <cmath>

#include <Eigen/Eigenvalues>

#include "anatomy/fibres.h"
#include "core/error.h"

namespace proheart {
namespace {

bool usable(const Eigen::Vector3f& v) { return v.allFinite() && v.squaredNorm() > 1e-12f; }

}  // namespace

Points sheets_for_fibres(const TetMesh& mesh, const SurfaceMap& surfaces, const Points& fibres,
                         const LdrbParams& params) {
  const FibreField rule = ldrb_fibres(mesh, surfaces, params);
  Points sheets(fibres.rows(), 3);
  for (Eigen::Index t = 0; t < fibres.rows(); ++t) {
    const Vec3 f = fibres.row(t).transpose(), s0 = rule.sheets.row(t).transpose();
    const Vec3 sh = s0 - s0.dot(f) * f;
    sheets.row(t) = (sh.norm() > 1e-3 ? sh.normalized() : f.unitOrthogonal()).transpose();
  }
  return sheets;
}

Mask3 vector_support(const VectorImage3& vectors) {
  Mask3 m = vectors.like<std::uint8_t>(0);
  for (std::size_t i = 0; i < vectors.size(); ++i) m[i] = usable(vectors[i]) ? 1 : 0;
  return m;
}

VectorFibres map_vector_fibres(const TetMesh& mesh, const VectorImage3& vectors, const AffineMap& mesh_to_image,
                               const VectorFibreParams& params, const std::string& source) {
  PROHEART_REQUIRE(!vectors.empty(), source, "vectors", "the vector image is empty");
  const Mat3 L = vectors.affine().block<3, 3>(0, 0).inverse();
  const Vec3 o = vectors.affine().block<3, 1>(0, 3);
  const Mat3 back = mesh_to_image.A.inverse();  // image directions -> mesh directions
  const Vec3i dims = vectors.dims();
  const int r = params.search_voxels;

  VectorFibres out;
  out.fibres.resize(mesh.tet_count(), 3);
  std::size_t missing = 0;
  Eigen::Index first_missing = -1;
  Vec3 first_missing_at = Vec3::Zero();
  double coherence_sum = 0;
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 4; ++k) c += mesh.points.row(mesh.tets(t, k)).transpose();
    c /= 4;
    const Vec3 u = L * (mesh_to_image(c) - o);
    Mat3 S = Mat3::Zero();
    double W = 0;
    const bool near_grid = (u.array() > -r - 1).all() && (u.array() < dims.cast<double>().array() + r + 1).all();
    if (near_grid) {
      const Vec3 f = u.array().floor();
      const Vec3 d = u - f;
      const Vec3i base = f.cast<int>();
      for (int corner = 0; corner < 8; ++corner) {
        const Vec3i ijk = base + Vec3i(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
        if (!vectors.geometry().inside(ijk)) continue;
        const Eigen::Vector3f& v = vectors(ijk.x(), ijk.y(), ijk.z());
        if (!usable(v)) continue;
        const double w = (corner & 1 ? d.x() : 1 - d.x()) * (corner & 2 ? d.y() : 1 - d.y()) *
                         (corner & 4 ? d.z() : 1 - d.z());
        const Vec3 e = v.cast<double>().normalized();
        S += w * e * e.transpose();
        W += w;
      }
    }
    Vec3 fibre = Vec3::Zero();
    if (W > 1e-9) {
      Eigen::SelfAdjointEigenSolver<Mat3> es;
      es.computeDirect(S / W);
      const Vec3 l = es.eigenvalues();
      fibre = es.eigenvectors().col(2);
      coherence_sum += (l[2] - l[1]) / std::max(l.sum(), 1e-300);
      ++out.interpolated;
    } else if (Vec3i v; nearest_voxel_where(vectors, u, r, usable, v)) {
      fibre = vectors(v.x(), v.y(), v.z()).cast<double>().normalized();
      ++out.nearest;
      coherence_sum += 1;
    }
    if (fibre.squaredNorm() == 0) {
      if (missing++ == 0) {
        first_missing = t;
        first_missing_at = c;
      }
      continue;
    }
    const Vec3 f = back * fibre;
    out.fibres.row(t) = f.normalized().transpose();
  }
  PROHEART_REQUIRE(missing == 0, source, "vectors",
                   missing << " of " << mesh.tet_count()
                           << " tets fall where the vector image has only zero (or non-finite) vectors within "
                           << r << " voxels, the first tet " << first_missing << " at (" << first_missing_at.x() << ", "
                           << first_missing_at.y() << ", " << first_missing_at.z()
                           << ") mm: the image does not cover the mesh's myocardium");
  out.mean_coherence = mesh.tet_count() > 0 ? coherence_sum / static_cast<double>(mesh.tet_count()) : 0;
  return out;
}

}  // namespace proheart
