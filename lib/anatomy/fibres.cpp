#include "anatomy/fibres.h"

#include <algorithm>
#include <cmath>

#include "anatomy/lv_axes.h"
#include "core/error.h"
#include "core/log.h"
#include "fem/p1.h"
#include "fem/sparse_solver.h"

namespace proheart {
namespace {


std::vector<char> nodes_on(const SurfaceMap& s, const char* name, Eigen::Index n) {
  std::vector<char> on(static_cast<std::size_t>(n), 0);
  const auto it = s.find(name);
  if (it != s.end())
    for (Eigen::Index i = 0; i < it->second.size(); ++i) on[it->second.data()[i]] = 1;
  return on;
}

// Solves K x = 0 with x fixed on the nodes where `fixed` is set, for several boundary value
// vectors at once (one factorisation of the free block).
std::vector<Eigen::VectorXd> dirichlet_solve(const SparseMatrix& K, const std::vector<char>& fixed,
                                             const std::vector<Eigen::VectorXd>& values) {
  const Eigen::Index n = K.rows();
  std::vector<Eigen::Index> free_of(n, -1);
  Eigen::Index nf = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!fixed[i]) free_of[i] = nf++;
  std::vector<Eigen::Triplet<double>> tri;
  std::vector<Eigen::VectorXd> rhs(values.size(), Eigen::VectorXd::Zero(nf));
  for (Eigen::Index c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
      const Eigen::Index r = it.row();
      if (fixed[r]) continue;
      if (!fixed[c]) tri.emplace_back(free_of[r], free_of[c], it.value());
      else
        for (std::size_t v = 0; v < values.size(); ++v) rhs[v][free_of[r]] -= it.value() * values[v][c];
    }
  SparseMatrix A(nf, nf);
  A.setFromTriplets(tri.begin(), tri.end());
  const SparseSpdSolver solver(A, SparseSpdSolver::Backend::automatic, "LDRB Laplace matrix");
  std::vector<Eigen::VectorXd> out;
  for (std::size_t v = 0; v < values.size(); ++v) {
    Eigen::VectorXd x = values[v];
    const Eigen::VectorXd xf = solver.solve(rhs[v]);
    for (Eigen::Index i = 0; i < n; ++i)
      if (!fixed[i]) x[i] = xf[free_of[i]];
    out.push_back(std::move(x));
  }
  return out;
}

Eigen::Quaterniond frame_quaternion(const Vec3& e0, const Vec3& e1, const Vec3& e2) {
  Mat3 R;
  R.col(0) = e0, R.col(1) = e1, R.col(2) = e2;
  return Eigen::Quaterniond(R).normalized();
}

// Bayer's bislerp: among qb's equivalents under the frame symmetries (rotations by pi about
// each axis, and sign), the one closest to qa, then slerp.
Eigen::Quaterniond bislerp(const Eigen::Quaterniond& qa, const Eigen::Quaterniond& qb, double t) {
  const Eigen::Quaterniond sym[4] = {Eigen::Quaterniond(1, 0, 0, 0), Eigen::Quaterniond(0, 1, 0, 0),
                                     Eigen::Quaterniond(0, 0, 1, 0), Eigen::Quaterniond(0, 0, 0, 1)};
  Eigen::Quaterniond best = qb;
  double best_dot = -1;
  for (const auto& s : sym) {
    const Eigen::Quaterniond c = qb * s;
    const double d = std::abs(qa.dot(c));
    if (d > best_dot) best_dot = d, best = c;
  }
  if (qa.dot(best) < 0) best.coeffs() = -best.coeffs();
  return qa.slerp(t, best);
}

}  // namespace

double helix_angle_deg(const Vec3& f, const Vec3& e_circ, const Vec3& e_long) {
  double a = std::atan2(f.dot(e_long), f.dot(e_circ)) * 180.0 / kPi;
  if (a > 90) a -= 180;
  if (a <= -90) a += 180;
  return a;
}

LdrbFields ldrb_fields(const TetMesh& mesh, const SurfaceMap& surfaces) {
  const Eigen::Index n = mesh.point_count();
  PROHEART_REQUIRE(surfaces.count("lv_endo") && surfaces.count("epi"), "", "surfaces",
                   "rule-based fibres need the lv_endo and epi surfaces");
  const P1Geometry geo = p1_geometry(mesh);
  Conductivity iso;
  const SparseMatrix K = anisotropic_stiffness(mesh, geo, iso);

  const auto lv = nodes_on(surfaces, "lv_endo", n), rv = nodes_on(surfaces, "rv_endo", n),
             epi = nodes_on(surfaces, "epi", n), base = nodes_on(surfaces, "base", n);
  std::vector<char> fixed(n, 0);
  Eigen::VectorXd bl = Eigen::VectorXd::Zero(n), br = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    fixed[i] = lv[i] || rv[i] || epi[i];
    if (lv[i]) bl[i] = 1;
    else if (rv[i]) br[i] = 1;  // a node on both endocardia belongs to the LV
  }
  const auto t = dirichlet_solve(K, fixed, {bl, br});
  LdrbFields f;
  f.phi_lv = t[0];
  f.phi_rv = t[1];

  const LvAxes ax = compute_lv_axes(mesh.points, surfaces);
  if (std::count(base.begin(), base.end(), 1) > 0) {
    // Apex: the epicardial nodes within 1.5 mm (along the axis) of the epicardial apex.
    std::vector<char> fixed_ab(n, 0);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    int apex_nodes = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (base[i]) fixed_ab[i] = 1, b[i] = 1;
      else if (epi[i] && ax.length_mm - ax.axial(mesh.points.row(i).transpose()) < 1.5) fixed_ab[i] = 1, ++apex_nodes;
    }
    PROHEART_ASSERT(apex_nodes > 0, "no apex node");
    f.psi_ab = dirichlet_solve(K, fixed_ab, {b})[0];
  } else {
    PROHEART_WARN("no base surface: the apico-basal coordinate is the position along the LV long axis");
    f.psi_ab.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) f.psi_ab[i] = 1.0 - ax.axial(mesh.points.row(i).transpose()) / ax.length_mm;
  }
  return f;
}

FibreField ldrb_fibres(const TetMesh& mesh, const SurfaceMap& surfaces, const LdrbParams& p) {
  const LdrbFields fld = ldrb_fields(mesh, surfaces);
  const P1Geometry geo = p1_geometry(mesh);
  const LvAxes ax = compute_lv_axes(mesh.points, surfaces);
  const Eigen::Index m = mesh.tet_count();
  FibreField out;
  out.fibres.resize(m, 3);
  out.sheets.resize(m, 3);
  out.transmural.resize(m);
  const double deg = kPi / 180.0;

  for (Eigen::Index t = 0; t < m; ++t) {
    const auto& G = geo.grad[t];
    double pl = 0, pr = 0;
    Vec3 gl = Vec3::Zero(), gr = Vec3::Zero(), gab = Vec3::Zero();
    for (int k = 0; k < 4; ++k) {
      const int v = mesh.tets(t, k);
      pl += 0.25 * fld.phi_lv[v];
      pr += 0.25 * fld.phi_rv[v];
      gl += fld.phi_lv[v] * G.row(k).transpose();
      gr += fld.phi_rv[v] * G.row(k).transpose();
      gab += fld.psi_ab[v] * G.row(k).transpose();
    }
    if (gab.squaredNorm() < 1e-24) gab = -ax.axis;  // toward the base

    // Frame of one ventricle: transmural e_t = -grad(phi) (endo -> epi), apico-basal e_l
    // orthogonal to it, circumferential e_c = e_l x e_t; fibre rotated by the helix angle.
    auto frame = [&](const Vec3& grad_phi, double depth, Eigen::Quaterniond& q) {
      Vec3 et = -grad_phi;
      if (et.squaredNorm() < 1e-24) et = (gab.unitOrthogonal());
      et.normalize();
      Vec3 el = gab - gab.dot(et) * et;
      if (el.squaredNorm() < 1e-24) el = et.unitOrthogonal();
      el.normalize();
      const Vec3 ec = el.cross(et);
      const double a = (p.alpha_endo_deg + (p.alpha_epi_deg - p.alpha_endo_deg) * depth) * deg;
      const double b = (p.beta_endo_deg + (p.beta_epi_deg - p.beta_endo_deg) * depth) * deg;
      const Vec3 f = std::cos(a) * ec + std::sin(a) * el;
      // Sheet: the transmural direction turned by the sheet angle about the fibre.
      const Vec3 s0 = et;
      const Vec3 s = std::cos(b) * s0 + std::sin(b) * f.cross(s0);
      q = frame_quaternion(f, s, f.cross(s));
    };
    const double depth_lv = std::clamp(1.0 - pl, 0.0, 1.0), depth_rv = std::clamp(1.0 - pr, 0.0, 1.0);
    Eigen::Quaterniond q_lv, q_rv;
    frame(gl, depth_lv, q_lv);
    double d = 0, depth = depth_lv;
    Eigen::Quaterniond q = q_lv;
    if (pl + pr > 1e-12 && pr > 0) {
      d = pr / (pl + pr);
      frame(gr, depth_rv, q_rv);
      q = bislerp(q_lv, q_rv, d);
      depth = (1 - d) * depth_lv + d * depth_rv;
    }
    const Mat3 R = q.toRotationMatrix();
    out.fibres.row(t) = R.col(0).normalized().transpose();
    out.sheets.row(t) = R.col(1).normalized().transpose();
    out.transmural[t] = depth;
  }
  return out;
}

}  // namespace proheart
