#include "fem/elasticity.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

#include "core/error.h"
#include "core/text.h"
#include "fem/sparse_solver.h"

namespace proheart {

namespace {


using Grad = Eigen::Matrix<double, 4, 3>;
using Vec12 = Eigen::Matrix<double, 12, 1>;

// Voigt index -> tensor index pair, order (xx, yy, zz, yz, xz, xy).
constexpr int kVoigt[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};

// A unit vector orthogonal to the unit `f`.
Vec3 any_orthogonal(const Vec3& f) {
  const Vec3 a = std::abs(f.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (a - a.dot(f) * f).normalized();
}

bool is_isotropic(const TransverselyIsotropicMaterial& m) {
  const double g_iso = m.E_across_kPa / (2.0 * (1.0 + m.nu_across));
  return m.E_along_kPa == m.E_across_kPa && m.nu_along == m.nu_across &&
         (m.G_along_kPa <= 0 || std::abs(m.G_along_kPa - g_iso) <= 1e-12 * g_iso);
}

// Checks everything elastic_stiffness and CorotationalElasticity read; returns C_fibre.
Mat6 validate(const TetMesh& mesh, const P1Geometry& geo, const ElasticityParams& p,
              const std::string& source) {
  const Eigen::Index m = mesh.tet_count();
  const Mat6 C = elasticity_matrix_fibre_frame(p.material, source);
  PROHEART_REQUIRE(static_cast<Eigen::Index>(geo.volume.size()) == m &&
                       static_cast<Eigen::Index>(geo.grad.size()) == m,
                   source, "geometry", "geometry has " << geo.volume.size() << " tets, mesh " << m);
  PROHEART_REQUIRE(p.fibres.rows() == 0 || p.fibres.rows() == m, source, "fibres",
                   "expected " << m << " rows (one per tet), got " << p.fibres.rows());
  PROHEART_REQUIRE(p.fibres.rows() != 0 || is_isotropic(p.material), source, "fibres",
                   "a transversely isotropic material (E_along " << p.material.E_along_kPa
                       << " kPa, E_across " << p.material.E_across_kPa << " kPa, nu_along "
                       << p.material.nu_along << ", nu_across " << p.material.nu_across
                       << ") needs one fibre per tet");
  PROHEART_REQUIRE(p.tet_scale.empty() || static_cast<Eigen::Index>(p.tet_scale.size()) == m,
                   source, "tet_scale", "expected " << m << " values, got " << p.tet_scale.size());
  for (Eigen::Index t = 0; t < m; ++t) {
    if (p.fibres.rows() != 0) {
      const double len = p.fibres.row(t).norm();
      PROHEART_REQUIRE(std::isfinite(len) && std::abs(len - 1.0) <= 1e-3, source, indexed("fibres", t),
                       "fibre of tet " << t << " (" << p.fibres.row(t)
                                       << ") must be a finite unit vector, |f| = " << len);
    }
    if (!p.tet_scale.empty()) {
      const double s = p.tet_scale[static_cast<std::size_t>(t)];
      PROHEART_REQUIRE(std::isfinite(s) && s > 0, source, indexed("tet_scale", t),
                       "stiffness multiplier must be finite and > 0, got " << s);
    }
  }
  return C;
}

// World elasticity matrix of tet t (params validated).
Mat6 tet_C(const Mat6& C_fibre, const ElasticityParams& p, Eigen::Index t) {
  const double s = p.tet_scale.empty() ? 1.0 : p.tet_scale[static_cast<std::size_t>(t)];
  if (p.fibres.rows() == 0) return s * C_fibre;  // isotropic: frame-free
  return s * elasticity_matrix_world(C_fibre, p.fibres.row(t).transpose().normalized());
}

// Compressed 3N by 3N pattern of a P1 vector problem: node columns with sorted node rows,
// each node pair a dense 3 by 3 block. Entry (3i+a, 3j+b) sits at
// col_ptr[3j+b] + 3 pos(i in column j) + a.
struct BlockPattern {
  std::vector<int> node_ptr, node_rows;  // CSR-like per node column
  std::vector<Eigen::Index> slot;        // #M * 16: offset of block (a, b) of tet t in column 3j
  Eigen::Index n = 0;

  explicit BlockPattern(const TetMesh& mesh) : n(mesh.point_count()) {
    std::vector<std::vector<int>> cols(static_cast<std::size_t>(n));
    for (Eigen::Index t = 0; t < mesh.tet_count(); ++t)
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) cols[static_cast<std::size_t>(mesh.tets(t, b))].push_back(mesh.tets(t, a));
    node_ptr.assign(static_cast<std::size_t>(n) + 1, 0);
    for (Eigen::Index j = 0; j < n; ++j) {
      auto& c = cols[static_cast<std::size_t>(j)];
      std::sort(c.begin(), c.end());
      c.erase(std::unique(c.begin(), c.end()), c.end());
      node_ptr[static_cast<std::size_t>(j) + 1] = node_ptr[static_cast<std::size_t>(j)] + static_cast<int>(c.size());
    }
    node_rows.reserve(static_cast<std::size_t>(node_ptr.back()));
    for (const auto& c : cols) node_rows.insert(node_rows.end(), c.begin(), c.end());
    slot.resize(static_cast<std::size_t>(mesh.tet_count()) * 16);
    for (Eigen::Index t = 0; t < mesh.tet_count(); ++t)
      for (int b = 0; b < 4; ++b) {
        const int j = mesh.tets(t, b);
        const auto first = node_rows.begin() + node_ptr[static_cast<std::size_t>(j)];
        const auto last = node_rows.begin() + node_ptr[static_cast<std::size_t>(j) + 1];
        for (int a = 0; a < 4; ++a) {
          const auto pos = std::lower_bound(first, last, mesh.tets(t, a)) - first;
          slot[static_cast<std::size_t>(t) * 16 + static_cast<std::size_t>(4 * b + a)] = col_start(j, 0) + 3 * pos;
        }
      }
  }
  Eigen::Index degree(int j) const { return node_ptr[static_cast<std::size_t>(j) + 1] - node_ptr[static_cast<std::size_t>(j)]; }
  Eigen::Index col_start(int j, int b) const { return 9 * Eigen::Index(node_ptr[static_cast<std::size_t>(j)]) + 3 * b * degree(j); }
  Eigen::Index nnz() const { return 9 * Eigen::Index(node_ptr.back()); }

  // Assembles element matrices ke(t) (12 by 12, local dofs 3 a + c).
  template <class ElementMatrix>
  SparseMatrix assemble(const TetMesh& mesh, ElementMatrix&& ke) const {
    std::vector<int> outer(static_cast<std::size_t>(3 * n) + 1), inner(static_cast<std::size_t>(nnz()));
    std::vector<double> values(static_cast<std::size_t>(nnz()), 0.0);
    for (Eigen::Index j = 0; j < n; ++j)
      for (int b = 0; b < 3; ++b) {
        const Eigen::Index s = col_start(static_cast<int>(j), b);
        outer[static_cast<std::size_t>(3 * j + b)] = static_cast<int>(s);
        Eigen::Index k = s;
        for (int r = node_ptr[static_cast<std::size_t>(j)]; r < node_ptr[static_cast<std::size_t>(j) + 1]; ++r)
          for (int a = 0; a < 3; ++a) inner[static_cast<std::size_t>(k++)] = 3 * node_rows[static_cast<std::size_t>(r)] + a;
      }
    outer.back() = static_cast<int>(nnz());
    for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
      const Mat12 K = ke(t);
      for (int b = 0; b < 4; ++b) {
        const Eigen::Index dj = degree(mesh.tets(t, b));
        for (int a = 0; a < 4; ++a) {
          const Eigen::Index s = slot[static_cast<std::size_t>(t) * 16 + static_cast<std::size_t>(4 * b + a)];
          for (int cb = 0; cb < 3; ++cb)
            for (int ca = 0; ca < 3; ++ca)
              values[static_cast<std::size_t>(s + 3 * cb * dj + ca)] += K(3 * a + ca, 3 * b + cb);
        }
      }
    }
    const Eigen::Map<const SparseMatrix> map(3 * n, 3 * n, nnz(), outer.data(), inner.data(), values.data());
    return SparseMatrix(map);
  }
};

// Scaled Newton iteration for the orthogonal polar factor; false if it did not converge.
bool polar_newton(const Mat3& F, Mat3& R) {
  Mat3 X = F;
  bool scale = true;
  for (int it = 0; it < 40; ++it) {
    // X^-T = cofactor(X) / det X
    Mat3 cof;
    cof.col(0) = X.col(1).cross(X.col(2));
    cof.col(1) = X.col(2).cross(X.col(0));
    cof.col(2) = X.col(0).cross(X.col(1));
    const double det = X.col(0).dot(cof.col(0));
    if (!(det > 0) || !std::isfinite(det)) return false;
    const Mat3 Xit = cof / det;
    double g = 1.0;
    if (scale) {
      g = std::sqrt(std::sqrt(Xit.squaredNorm() / X.squaredNorm()));
      if (std::abs(g - 1.0) < 1e-3) scale = false;
    }
    const Mat3 Xn = 0.5 * (g * X + Xit / g);
    const double d = (Xn - X).lpNorm<Eigen::Infinity>();
    X = Xn;
    if (d < 1e-9 && !scale) {
      R = X;
      return true;
    }
  }
  return false;
}

Mat3 polar_svd(const Mat3& F) {
  const Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(2) = -U.col(2);
  return U * V.transpose();
}

Mat3 element_positions_matrix(const TetMesh& mesh, Eigen::Index t, const Eigen::VectorXd& u,
                              const P1Geometry& geo) {
  // F = I + sum_i u_i grad N_i^T
  Mat3 F = Mat3::Identity();
  const Grad& G = geo.grad[static_cast<std::size_t>(t)];
  for (int i = 0; i < 4; ++i) F.noalias() += u.segment<3>(3 * mesh.tets(t, i)) * G.row(i);
  return F;
}

}  // namespace

TransverselyIsotropicMaterial isotropic_material(double E_kPa, double nu) {
  TransverselyIsotropicMaterial m;
  m.E_along_kPa = m.E_across_kPa = E_kPa;
  m.nu_along = m.nu_across = nu;
  m.G_along_kPa = 0.0;
  return m;
}

Mat6 elasticity_matrix_fibre_frame(const TransverselyIsotropicMaterial& m, const std::string& source) {
  PROHEART_REQUIRE(std::isfinite(m.E_along_kPa) && m.E_along_kPa > 0, source, "E_along_kPa",
                   "Young's modulus along the fibre must be > 0 kPa, got " << m.E_along_kPa);
  PROHEART_REQUIRE(std::isfinite(m.E_across_kPa) && m.E_across_kPa > 0, source, "E_across_kPa",
                   "Young's modulus across the fibre must be > 0 kPa, got " << m.E_across_kPa);
  PROHEART_REQUIRE(std::isfinite(m.G_along_kPa), source, "G_along_kPa",
                   "shear modulus must be finite, got " << m.G_along_kPa);
  PROHEART_REQUIRE(std::isfinite(m.nu_across) && m.nu_across > -1 && m.nu_across < 1, source,
                   "nu_across", "transverse Poisson ratio must be in (-1, 1), got " << m.nu_across);
  const double Ef = m.E_along_kPa, Et = m.E_across_kPa, nfs = m.nu_along, nsn = m.nu_across;
  PROHEART_REQUIRE(std::isfinite(nfs), source, "nu_along", "must be finite, got " << nfs);
  const double nsf = nfs * Et / Ef;
  PROHEART_REQUIRE(1.0 - nsn - 2.0 * nfs * nsf > 0, source, "nu_along",
                   "the material is unstable (compliance not positive definite): 1 - nu_across - "
                   "2 nu_along^2 E_across/E_along = "
                       << 1.0 - nsn - 2.0 * nfs * nsf << " (expected > 0; nu_along " << nfs
                       << ", nu_across " << nsn << ")");
  const double G = m.G_along_kPa > 0 ? m.G_along_kPa : Et / (2.0 * (1.0 + nsn));
  Mat6 S = Mat6::Zero();
  S(0, 0) = 1.0 / Ef;
  S(1, 1) = S(2, 2) = 1.0 / Et;
  S(0, 1) = S(1, 0) = S(0, 2) = S(2, 0) = -nfs / Ef;
  S(1, 2) = S(2, 1) = -nsn / Et;
  S(3, 3) = 2.0 * (1.0 + nsn) / Et;
  S(4, 4) = S(5, 5) = 1.0 / G;
  const Eigen::LLT<Mat6> llt(S);
  PROHEART_REQUIRE(llt.info() == Eigen::Success, source, "material",
                   "compliance is not positive definite");
  Mat6 C = llt.solve(Mat6::Identity());
  return 0.5 * (C + C.transpose());
}

Mat6 elasticity_matrix_rotated(const Mat6& C_frame, const Mat3& Q) {
  // Bond stress matrix: M(I, J) = Q(i,k) Q(j,l) + [k != l] Q(i,l) Q(j,k), I = (i,j), J = (k,l).
  Mat6 M;
  for (int I = 0; I < 6; ++I)
    for (int J = 0; J < 6; ++J) {
      const int i = kVoigt[I][0], j = kVoigt[I][1], k = kVoigt[J][0], l = kVoigt[J][1];
      M(I, J) = Q(i, k) * Q(j, l) + (k != l ? Q(i, l) * Q(j, k) : 0.0);
    }
  const Mat6 C = M * C_frame * M.transpose();
  return 0.5 * (C + C.transpose());
}

Mat6 elasticity_matrix_world(const Mat6& C_fibre, const Vec3& f) {
  const Vec3 fu = f.normalized();
  Mat3 Q;
  Q.col(0) = fu;
  Q.col(1) = any_orthogonal(fu);
  Q.col(2) = fu.cross(Q.col(1));
  return elasticity_matrix_rotated(C_fibre, Q);
}

Mat3 polar_rotation(const Mat3& F, bool* inverted) {
  const bool inv = !(F.determinant() > 0);
  if (inverted) *inverted = inv;
  Mat3 R;
  if (!inv && polar_newton(F, R)) return R;
  return polar_svd(F);
}

Mat12 element_stiffness(const Eigen::Matrix<double, 4, 3>& grad, double volume, const Mat6& C) {
  Eigen::Matrix<double, 6, 12> B = Eigen::Matrix<double, 6, 12>::Zero();
  for (int a = 0; a < 4; ++a) {
    const double gx = grad(a, 0), gy = grad(a, 1), gz = grad(a, 2);
    const int c = 3 * a;
    B(0, c) = gx;
    B(1, c + 1) = gy;
    B(2, c + 2) = gz;
    B(3, c + 1) = gz;
    B(3, c + 2) = gy;
    B(4, c) = gz;
    B(4, c + 2) = gx;
    B(5, c) = gy;
    B(5, c + 1) = gx;
  }
  Mat12 K = volume * (B.transpose() * C * B);
  return 0.5 * (K + K.transpose());
}

SparseMatrix elastic_stiffness(const TetMesh& mesh, const P1Geometry& geo, const ElasticityParams& params,
                               const std::string& source) {
  const Mat6 Cf = validate(mesh, geo, params, source);
  const BlockPattern pattern(mesh);
  return pattern.assemble(mesh, [&](Eigen::Index t) {
    return element_stiffness(geo.grad[static_cast<std::size_t>(t)], geo.volume[static_cast<std::size_t>(t)],
                             tet_C(Cf, params, t));
  });
}

void add_active_stress_forces(const TetMesh& mesh, const P1Geometry& geo, const Points& fibres,
                              const std::vector<double>& sigma_kPa, Eigen::VectorXd& F,
                              const std::vector<Mat3>* rotations) {
  const Eigen::Index m = mesh.tet_count();
  PROHEART_ASSERT(fibres.rows() == m && static_cast<Eigen::Index>(sigma_kPa.size()) == m &&
                      F.size() == 3 * mesh.point_count() &&
                      (!rotations || static_cast<Eigen::Index>(rotations->size()) == m),
                  "add_active_stress_forces: sizes (fibres " << fibres.rows() << ", sigma "
                                                              << sigma_kPa.size() << ", F " << F.size()
                                                              << ") do not match the mesh");
  for (Eigen::Index t = 0; t < m; ++t) {
    const double s = sigma_kPa[static_cast<std::size_t>(t)];
    if (s == 0.0) continue;
    const Vec3 f = fibres.row(t).transpose();
    // (R f) . (R grad N_i) = f . grad N_i: only the direction of the force rotates.
    const Vec3 fr = rotations ? Vec3((*rotations)[static_cast<std::size_t>(t)] * f) : f;
    const Grad& G = geo.grad[static_cast<std::size_t>(t)];
    const double w = geo.volume[static_cast<std::size_t>(t)] * s;
    for (int i = 0; i < 4; ++i) F.segment<3>(3 * mesh.tets(t, i)) -= (w * G.row(i).dot(f)) * fr;
  }
}

CorotationalElasticity::CorotationalElasticity(const TetMesh& mesh, const P1Geometry& geo,
                                               const ElasticityParams& params, const std::string& source)
    : mesh_(&mesh), geo_(&geo) {
  const Mat6 Cf = validate(mesh, geo, params, source);
  Ke_.resize(static_cast<std::size_t>(mesh.tet_count()));
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t)
    Ke_[static_cast<std::size_t>(t)] = element_stiffness(
        geo.grad[static_cast<std::size_t>(t)], geo.volume[static_cast<std::size_t>(t)], tet_C(Cf, params, t));
  const BlockPattern pattern(mesh);
  K0_ = pattern.assemble(mesh, [&](Eigen::Index t) -> const Mat12& { return Ke_[static_cast<std::size_t>(t)]; });
}

void CorotationalElasticity::internal_forces(const Eigen::VectorXd& u, Eigen::VectorXd& f,
                                             std::vector<Mat3>& rotations, long* inverted) const {
  const TetMesh& mesh = *mesh_;
  const Eigen::Index n = mesh.point_count(), m = mesh.tet_count();
  PROHEART_ASSERT(u.size() == 3 * n, "internal_forces: u has " << u.size() << " entries, expected " << 3 * n);
  if (f.size() != 3 * n) f.resize(3 * n);
  f.setZero();
  if (static_cast<Eigen::Index>(rotations.size()) != m) rotations.resize(static_cast<std::size_t>(m));
  long bad = 0;
  for (Eigen::Index t = 0; t < m; ++t) {
    int v[4];
    for (int i = 0; i < 4; ++i) v[i] = mesh.tets(t, i);
    const Mat3 F = element_positions_matrix(mesh, t, u, *geo_);
    bool inv = false;
    const Mat3 R = polar_rotation(F, &inv);
    bad += inv ? 1 : 0;
    rotations[static_cast<std::size_t>(t)] = R;
    // R^T x - X = R^T (X + u) - X, per vertex.
    Vec12 d;
    for (int i = 0; i < 4; ++i) {
      const Vec3 X = mesh.points.row(v[i]).transpose();
      d.segment<3>(3 * i).noalias() = R.transpose() * (X + u.segment<3>(3 * v[i])) - X;
    }
    const Vec12 y = Ke_[static_cast<std::size_t>(t)] * d;
    for (int i = 0; i < 4; ++i) f.segment<3>(3 * v[i]).noalias() += R * y.segment<3>(3 * i);
  }
  if (inverted) *inverted = bad;
}

void CorotationalElasticity::apply_rotated_stiffness(const std::vector<Mat3>& rotations,
                                                     const Eigen::VectorXd& v, Eigen::VectorXd& out) const {
  const TetMesh& mesh = *mesh_;
  const Eigen::Index n = mesh.point_count(), m = mesh.tet_count();
  PROHEART_ASSERT(v.size() == 3 * n && static_cast<Eigen::Index>(rotations.size()) == m,
                  "apply_rotated_stiffness: sizes do not match the mesh");
  if (out.size() != 3 * n) out.resize(3 * n);
  out.setZero();
  for (Eigen::Index t = 0; t < m; ++t) {
    const Mat3& R = rotations[static_cast<std::size_t>(t)];
    Vec12 d;
    for (int i = 0; i < 4; ++i) d.segment<3>(3 * i).noalias() = R.transpose() * v.segment<3>(3 * mesh.tets(t, i));
    const Vec12 y = Ke_[static_cast<std::size_t>(t)] * d;
    for (int i = 0; i < 4; ++i) out.segment<3>(3 * mesh.tets(t, i)).noalias() += R * y.segment<3>(3 * i);
  }
}

void add_pressure_forces(const Points& X, const Triangles& tris, double p_kPa, Eigen::VectorXd& F) {
  PROHEART_ASSERT(F.size() == 3 * X.rows(), "add_pressure_forces: F has " << F.size() << " entries, expected "
                                                                          << 3 * X.rows());
  for (Eigen::Index k = 0; k < tris.rows(); ++k) {
    const Vec3 a = X.row(tris(k, 0)).transpose(), b = X.row(tris(k, 1)).transpose(),
               c = X.row(tris(k, 2)).transpose();
    const Vec3 f = (p_kPa / 6.0) * (b - a).cross(c - a);  // p A n / 3, A n = (b-a)x(c-a)/2
    for (int i = 0; i < 3; ++i) F.segment<3>(3 * tris(k, i)) += f;
  }
}

long count_inverted_tets(const TetMesh& mesh, const P1Geometry& geo, const Eigen::VectorXd& u,
                         double* min_ratio) {
  PROHEART_ASSERT(u.size() == 3 * mesh.point_count(), "count_inverted_tets: u has " << u.size() << " entries");
  long bad = 0;
  double lo = std::numeric_limits<double>::infinity();
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    Vec3 x[4];
    for (int i = 0; i < 4; ++i)
      x[i] = mesh.points.row(mesh.tets(t, i)).transpose() + u.segment<3>(3 * mesh.tets(t, i));
    const double vol = (x[1] - x[0]).cross(x[2] - x[0]).dot(x[3] - x[0]) / 6.0;
    bad += vol <= 0 ? 1 : 0;
    lo = std::min(lo, vol / geo.volume[static_cast<std::size_t>(t)]);
  }
  if (min_ratio) *min_ratio = mesh.tet_count() ? lo : 1.0;
  return bad;
}

void remove_rigid_motion(const TetMesh& mesh, const P1Geometry& geo, Eigen::VectorXd& u) {
  const Eigen::Index n = mesh.point_count();
  PROHEART_ASSERT(u.size() == 3 * n, "remove_rigid_motion: u has " << u.size() << " entries");
  const Eigen::VectorXd m = lumped_mass(mesh, geo);
  Vec3 c = Vec3::Zero();
  for (Eigen::Index i = 0; i < n; ++i) c += m[i] * mesh.points.row(i).transpose();
  c /= m.sum();
  // G_i = [I, -[r_i]x] (rotation w gives w x r_i = -[r_i]x w); A = G^T M G, b = G^T M u.
  Mat6 A = Mat6::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  auto modes = [&](Eigen::Index i) {
    const Vec3 r = mesh.points.row(i).transpose() - c;
    Eigen::Matrix<double, 3, 6> G;
    G.leftCols<3>().setIdentity();
    G.rightCols<3>() << 0, r.z(), -r.y(), -r.z(), 0, r.x(), r.y(), -r.x(), 0;
    return G;
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Matrix<double, 3, 6> G = modes(i);
    A.noalias() += m[i] * G.transpose() * G;
    b.noalias() += m[i] * G.transpose() * u.segment<3>(3 * i);
  }
  const Eigen::Matrix<double, 6, 1> coef = A.ldlt().solve(b);
  for (Eigen::Index i = 0; i < n; ++i) u.segment<3>(3 * i) -= modes(i) * coef;
}

Eigen::VectorXd solve_free_body(const TetMesh& mesh, const P1Geometry& geo, const SparseMatrix& K,
                                const Eigen::VectorXd& F, double* residual) {
  const Eigen::Index n = mesh.point_count();
  PROHEART_ASSERT(K.rows() == 3 * n && K.cols() == 3 * n && F.size() == 3 * n,
                  "solve_free_body: sizes of K (" << K.rows() << ") and F (" << F.size() << ") vs 3N = " << 3 * n);
  PROHEART_ASSERT(n >= 3, "solve_free_body: fewer than 3 nodes");
  // 3-2-1 supports: A and B the extreme nodes along the longest bounding-box axis, C the node
  // farthest from line AB; A holds 3 dofs, B the 2 axes other than AB's main axis, C the axis
  // of the plane ABC's normal.
  const BBox3 box = bounding_box(mesh.points);
  int axis = 0;
  box.size().maxCoeff(&axis);
  Eigen::Index A = 0, B = 0;
  mesh.points.col(axis).minCoeff(&A);
  mesh.points.col(axis).maxCoeff(&B);
  const Vec3 pa = mesh.points.row(A).transpose(), d = mesh.points.row(B).transpose() - pa;
  Eigen::Index C = 0;
  double best = -1;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double s = d.cross(mesh.points.row(i).transpose() - pa).squaredNorm();
    if (s > best) best = s, C = i;
  }
  const Vec3 normal = d.cross(mesh.points.row(C).transpose() - pa);
  int j = 0, k = 0;
  d.cwiseAbs().maxCoeff(&j);
  normal.cwiseAbs().maxCoeff(&k);
  std::vector<char> fixed(static_cast<std::size_t>(3 * n), 0);
  for (int a = 0; a < 3; ++a) fixed[static_cast<std::size_t>(3 * A + a)] = 1;
  for (int a = 0; a < 3; ++a)
    if (a != j) fixed[static_cast<std::size_t>(3 * B + a)] = 1;
  fixed[static_cast<std::size_t>(3 * C + k)] = 1;
  std::vector<Eigen::Index> index(static_cast<std::size_t>(3 * n), -1);
  Eigen::Index nf = 0;
  for (Eigen::Index i = 0; i < 3 * n; ++i)
    if (!fixed[static_cast<std::size_t>(i)]) index[static_cast<std::size_t>(i)] = nf++;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<std::size_t>(K.nonZeros()));
  for (Eigen::Index col = 0; col < K.outerSize(); ++col) {
    const Eigen::Index jc = index[static_cast<std::size_t>(col)];
    if (jc < 0) continue;
    for (SparseMatrix::InnerIterator it(K, col); it; ++it) {
      const Eigen::Index ir = index[static_cast<std::size_t>(it.row())];
      if (ir >= 0) trip.emplace_back(ir, jc, it.value());
    }
  }
  SparseMatrix Kf(nf, nf);
  Kf.setFromTriplets(trip.begin(), trip.end());
  Eigen::VectorXd Ff(nf);
  for (Eigen::Index i = 0; i < 3 * n; ++i)
    if (index[static_cast<std::size_t>(i)] >= 0) Ff[index[static_cast<std::size_t>(i)]] = F[i];
  const SparseSpdSolver solver(Kf, SparseSpdSolver::Backend::automatic, "free-body stiffness (3-2-1 supports)");
  const Eigen::VectorXd uf = solver.solve(Ff);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * n);
  for (Eigen::Index i = 0; i < 3 * n; ++i)
    if (index[static_cast<std::size_t>(i)] >= 0) u[i] = uf[index[static_cast<std::size_t>(i)]];
  remove_rigid_motion(mesh, geo, u);
  if (residual) {
    const double fn = F.norm();
    *residual = fn > 0 ? (K * u - F).norm() / fn : (K * u).norm();
  }
  return u;
}

}  // namespace proheart
