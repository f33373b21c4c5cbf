#include "mechanics/dynamics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/checkpoint.h"
#include "core/error.h"
#include "core/log.h"

namespace proheart {

std::string time_scheme_name(TimeScheme s) { return s == TimeScheme::houbolt ? "houbolt" : "newmark"; }

TimeScheme parse_time_scheme(const std::string& name, const std::string& source) {
  if (name == "houbolt") return TimeScheme::houbolt;
  if (name == "newmark") return TimeScheme::newmark;
  throw InputError(source, "integrator", "expected houbolt or newmark, got \"" + name + "\"");
}

struct DynamicsStepper::Impl {
  std::unique_ptr<CorotationalElasticity> corot;
  std::unique_ptr<SparseSpdSolver> effective;  ///< A for the current dt
  std::unique_ptr<SparseSpdSolver> statics;    ///< K + S, on first static solve
  std::unique_ptr<SparseSpdSolver> newmark;    ///< houbolt: Newmark's matrix for a start out of equilibrium
  int start_steps = 0;                         ///< houbolt: Newmark steps left before Houbolt takes over
  double a_m = 0, a_c = 0;                     ///< A = (a_m + a_c alpha) M + (1 + a_c beta) K + S
  Eigen::MatrixXd rhs, sol;                    ///< work: [b, g_1..g_k] and A^-1 of it
};

namespace {

void check_positive(double v, const std::string& source, const char* field, bool allow_zero) {
  PROHEART_REQUIRE(std::isfinite(v) && (allow_zero ? v >= 0 : v > 0), source, field,
                   "must be " << (allow_zero ? ">= 0" : "> 0") << ", got " << v);
}

/// Solves the k by k Schur system for the pressures and forms U = Y + sum p_j W_j.
std::vector<double> couple(const std::vector<CavityCoupling>& cs, const Eigen::MatrixXd& X,
                           const Eigen::VectorXd& Uref, Eigen::VectorXd& U) {
  const int k = static_cast<int>(cs.size());
  U = X.col(0);
  if (k == 0) return {};
  Eigen::MatrixXd S(k, k);
  Eigen::VectorXd r(k);
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < k; ++j) S(i, j) = cs[i].g.dot(X.col(1 + j));
    S(i, i) += cs[i].c;
    r[i] = cs[i].d - cs[i].g.dot(X.col(0) - Uref);
  }
  const Eigen::VectorXd p = S.fullPivLu().solve(r);
  std::vector<double> out(static_cast<std::size_t>(k));
  for (int j = 0; j < k; ++j) {
    U += p[j] * X.col(1 + j);
    out[static_cast<std::size_t>(j)] = p[j];
  }
  return out;
}

}  // namespace

DynamicsStepper::DynamicsStepper(const TetMesh& mesh, const DynamicsParams& params, const std::string& source)
    : impl_(std::make_unique<Impl>()), mesh_(&mesh), p_(params), source_(source) {
  check_positive(p_.density_mg_per_mm3, source, "density_mg_per_mm3", false);
  check_positive(p_.rayleigh_alpha_per_ms, source, "rayleigh_alpha_per_ms", true);
  check_positive(p_.rayleigh_beta_ms, source, "rayleigh_beta_ms", true);
  check_positive(p_.dt_ms, source, "dt_ms", false);
  check_positive(p_.length_dependence, source, "length_dependence", true);
  PROHEART_REQUIRE(std::isfinite(p_.max_inverted_fraction) && p_.max_inverted_fraction >= 0 &&
                       p_.max_inverted_fraction <= 0.01,
                   source, "max_inverted_fraction", "must be in [0, 0.01], got " << p_.max_inverted_fraction);
  const Eigen::Index n = mesh.point_count();
  PROHEART_REQUIRE(p_.spring_stiffness.size() == 0 || p_.spring_stiffness.size() == n, source,
                   "spring_stiffness", "expected " << n << " values, got " << p_.spring_stiffness.size());
  for (Eigen::Index i = 0; i < p_.spring_stiffness.size(); ++i)
    PROHEART_REQUIRE(std::isfinite(p_.spring_stiffness[i]) && p_.spring_stiffness[i] >= 0, source,
                     "spring_stiffness[" + std::to_string(i) + "]", "must be >= 0, got " << p_.spring_stiffness[i]);
  geo_ = p1_geometry(mesh, source);
  mass_ = proheart::lumped_mass(mesh, geo_) * p_.density_mg_per_mm3;
  mdiag_.resize(3 * n);
  S_ = Eigen::VectorXd::Zero(3 * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      mdiag_[3 * i + a] = mass_[i];
      if (p_.spring_stiffness.size()) S_[3 * i + a] = p_.spring_stiffness[i];
    }
  if (p_.corotational) {
    impl_->corot = std::make_unique<CorotationalElasticity>(mesh, geo_, p_.elasticity, source);
    K_ = impl_->corot->rest_stiffness();
  } else {
    K_ = elastic_stiffness(mesh, geo_, p_.elasticity, source);
  }
  if (p_.scheme == TimeScheme::houbolt) {
    impl_->a_m = 2.0 / (p_.dt_ms * p_.dt_ms);
    impl_->a_c = 11.0 / (6.0 * p_.dt_ms);
  } else {
    impl_->a_m = 4.0 / (p_.dt_ms * p_.dt_ms);
    impl_->a_c = 2.0 / p_.dt_ms;
  }
  impl_->effective = factor_effective(impl_->a_m, impl_->a_c, time_scheme_name(p_.scheme));
  PROHEART_INFO("mechanics: factored the " << time_scheme_name(p_.scheme) << " effective matrix (" << 3 * n
                                           << " dofs, dt " << p_.dt_ms << " ms)");
  start(0.0);
}

DynamicsStepper::~DynamicsStepper() = default;

std::unique_ptr<SparseSpdSolver> DynamicsStepper::factor_effective(double a_m, double a_c, const std::string& what) {
  const Eigen::Index nd = 3 * mesh_->point_count();
  SparseMatrix A = (1.0 + a_c * p_.rayleigh_beta_ms) * K_;
  for (Eigen::Index d = 0; d < nd; ++d) A.coeffRef(d, d) += (a_m + a_c * p_.rayleigh_alpha_per_ms) * mdiag_[d] + S_[d];
  A.makeCompressed();
  ++factorisations_;
  return std::make_unique<SparseSpdSolver>(A, SparseSpdSolver::Backend::cholmod_supernodal,
                                           "the effective matrix of " + what);
}

Eigen::VectorXd DynamicsStepper::active_forces(const std::vector<double>& sigma) const {
  Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * mesh_->point_count());
  PROHEART_REQUIRE(p_.elasticity.fibres.rows() == mesh_->tet_count(), source_, "fibres",
                   "an active stress needs one fibre per tet");
  const std::vector<double>* s = &sigma;
  std::vector<double> scaled;
  if (p_.length_dependence > 0) {
    scaled = sigma;
    for (Eigen::Index t = 0; t < mesh_->tet_count(); ++t) {
      const auto ts = static_cast<std::size_t>(t);
      if (scaled[ts] == 0) continue;
      Mat3 Fd = Mat3::Identity();
      for (int i = 0; i < 4; ++i) Fd += U_.segment<3>(3 * mesh_->tets(t, i)) * geo_.grad[ts].row(i);
      const double lambda = (Fd * p_.elasticity.fibres.row(t).transpose()).norm();
      scaled[ts] *= std::clamp(1.0 + p_.length_dependence * (lambda - 1.0), 0.0, 2.0);
    }
    s = &scaled;
  }
  add_active_stress_forces(*mesh_, geo_, p_.elasticity.fibres, *s, F,
                           p_.corotational && !rotations_.empty() ? &rotations_ : nullptr);
  return F;
}

void DynamicsStepper::start(double t_ms, const Eigen::VectorXd& U0, const Eigen::VectorXd& V0,
                            const Eigen::VectorXd& F0) {
  const Eigen::Index nd = 3 * mesh_->point_count();
  PROHEART_ASSERT(U0.size() == 0 || U0.size() == nd, "U0 of size " << U0.size());
  PROHEART_ASSERT(V0.size() == 0 || V0.size() == nd, "V0 of size " << V0.size());
  PROHEART_ASSERT(F0.size() == 0 || F0.size() == nd, "F0 of size " << F0.size());
  t_ = t_ms;
  U_ = U0.size() ? U0 : Eigen::VectorXd::Zero(nd);
  V_ = V0.size() ? V0 : Eigen::VectorXd::Zero(nd);
  Eigen::VectorXd f = F0.size() ? F0 : Eigen::VectorXd::Zero(nd);
  // f(U0): internal force (corotational or linear) and springs; C V0 = alpha M V0 + beta K V0.
  if (impl_->corot) {
    Eigen::VectorXd fi;
    impl_->corot->internal_forces(U_, fi, rotations_);
    f -= fi;
  } else {
    f -= K_ * U_;
  }
  f -= S_.cwiseProduct(U_) + p_.rayleigh_alpha_per_ms * mdiag_.cwiseProduct(V_) + p_.rayleigh_beta_ms * (K_ * V_);
  A_ = f.cwiseQuotient(mdiag_);
  const double dt = p_.dt_ms;
  // Houbolt is not self-starting. From equilibrium (A0 ~ 0: the cycle's preload, a start at
  // rest) the Taylor history U_{-k} = U0 - k dt V0 + (k dt)^2/2 A0 is exact; out of equilibrium
  // (a sudden load, an initial deformation) it is not for steps long against the response, so
  // the first two steps are taken by Newmark (second order, unconditionally stable), factored
  // for that once.
  impl_->start_steps = 0;
  // Out of equilibrium: the unbalanced force M A0 is more than 1e-3 of the load (or, without a
  // load, any acceleration that moves a node by more than 1e-9 mm in a step).
  const double unbalanced = mdiag_.cwiseProduct(A_).cwiseAbs().maxCoeff();
  const double load = F0.size() ? F0.cwiseAbs().maxCoeff() : 0.0;
  PROHEART_DEBUG("mechanics: start: unbalanced force " << unbalanced << " mN against a load of " << load << " mN");
  const bool out_of_equilibrium =
      load > 0 ? unbalanced > 1e-3 * load : (0.5 * dt * dt * A_).cwiseAbs().maxCoeff() > 1e-9;
  if (p_.scheme == TimeScheme::houbolt && out_of_equilibrium) {
    impl_->start_steps = 2;
    if (!impl_->newmark) {
      impl_->newmark = factor_effective(4.0 / (dt * dt), 2.0 / dt, "newmark (houbolt's start)");
      PROHEART_INFO("mechanics: factored Newmark's matrix for Houbolt's start out of equilibrium");
    }
  }
  Um1_ = U_ - dt * V_ + 0.5 * dt * dt * A_;
  Um2_ = U_ - 2.0 * dt * V_ + 2.0 * dt * dt * A_;
}

Eigen::VectorXd DynamicsStepper::solve_static(const Eigen::VectorXd& F, const std::vector<CavityCoupling>& couplings,
                                              std::vector<double>& pressures) {
  const Eigen::Index nd = 3 * mesh_->point_count();
  if (!impl_->statics) {
    SparseMatrix A = K_;
    for (Eigen::Index d = 0; d < nd; ++d) A.coeffRef(d, d) += S_[d];
    A.makeCompressed();
    impl_->statics = std::make_unique<SparseSpdSolver>(A, SparseSpdSolver::Backend::cholmod_supernodal,
                                                       "K + springs (static solve; are the rigid motions held?)");
    ++factorisations_;
    PROHEART_INFO("mechanics: factored K + springs for a static solve");
  }
  Eigen::MatrixXd B(nd, 1 + static_cast<Eigen::Index>(couplings.size())), X;
  B.col(0) = F.size() ? F : Eigen::VectorXd::Zero(nd);
  for (std::size_t j = 0; j < couplings.size(); ++j)
    B.col(1 + static_cast<Eigen::Index>(j)) = couplings[j].h.size() ? couplings[j].h : couplings[j].g;
  impl_->statics->solve(B, X);
  Eigen::VectorXd U;
  pressures = couple(couplings, X, Eigen::VectorXd::Zero(nd), U);
  PROHEART_REQUIRE(U.allFinite(), source_, "", "the static solve gave non-finite displacements");
  return U;
}

std::vector<double> DynamicsStepper::step(const Eigen::VectorXd& F, const std::vector<double>* sigma,
                                          const std::vector<CavityCoupling>& couplings) {
  const Eigen::Index nd = 3 * mesh_->point_count();
  const double dt = p_.dt_ms;
  const double alpha = p_.rayleigh_alpha_per_ms, beta = p_.rayleigh_beta_ms;
  auto& rhs = impl_->rhs;
  rhs.resize(nd, 1 + static_cast<Eigen::Index>(couplings.size()));
  Eigen::VectorXd b = F.size() ? F : Eigen::VectorXd::Zero(nd);
  PROHEART_ASSERT(b.size() == nd, "load of size " << b.size() << ", expected " << nd);
  // Corotational: rotations at U_n, and the correction f(U_n) - K U_n moved to the right side.
  if (impl_->corot) {
    Eigen::VectorXd fi;
    impl_->corot->internal_forces(U_, fi, rotations_);
    b -= fi - K_ * U_;
  }
  if (sigma) b += active_forces(*sigma);
  // Inertia and damping of the history: C w = alpha M w + beta K w.
  Eigen::VectorXd wm, wc;
  const bool newmark = p_.scheme == TimeScheme::newmark || impl_->start_steps > 0;
  const double a_m = newmark ? 4.0 / (dt * dt) : impl_->a_m;
  if (!newmark) {
    wm = (5.0 * U_ - 4.0 * Um1_ + Um2_) / (dt * dt);
    wc = (18.0 * U_ - 9.0 * Um1_ + 2.0 * Um2_) / (6.0 * dt);
  } else {
    wm = a_m * U_ + (4.0 / dt) * V_ + A_;
    wc = (2.0 / dt) * U_ + V_;
  }
  b += mdiag_.cwiseProduct(wm + alpha * wc);
  if (beta > 0) b += beta * (K_ * wc);
  rhs.col(0) = b;
  for (std::size_t j = 0; j < couplings.size(); ++j) {
    const auto& c = couplings[j];
    PROHEART_ASSERT(c.g.size() == nd && (c.h.size() == 0 || c.h.size() == nd), "coupling of size " << c.g.size());
    rhs.col(1 + static_cast<Eigen::Index>(j)) = c.h.size() ? c.h : c.g;
  }
  const SparseSpdSolver& solver = *(impl_->start_steps > 0 ? impl_->newmark : impl_->effective);
  if (couplings.empty()) {  // one column: the vector solve skips the block path's copies
    Eigen::VectorXd y;
    solver.solve(b, y);
    impl_->sol = std::move(y);
  } else {
    solver.solve(rhs, impl_->sol);
  }
  Eigen::VectorXd U1;
  std::vector<double> pressures = couple(couplings, impl_->sol, U_, U1);
  const double t1 = t_ + dt;
  auto fail = [&](const std::string& what) {
    std::ostringstream os;
    os << "mechanics step " << steps_ + 1 << " (t = " << t1 << " ms, dt " << dt << " ms): " << what
       << "; try a smaller step (dt_ms " << dt / 4 << "), softer loads or a smaller sigma0";
    throw NumericalError(os.str());
  };
  if (!U1.allFinite()) fail("non-finite displacement");
  for (double p : pressures)
    if (!std::isfinite(p)) fail("non-finite cavity pressure");
  double min_ratio = 1;
  const long inverted = count_inverted_tets(*mesh_, geo_, U1, &min_ratio);
  const double tolerated = p_.corotational ? p_.max_inverted_fraction * static_cast<double>(mesh_->tet_count()) : 0.0;
  if (inverted > 0) {
    // Name the first one and where it is, so the user can look at the mesh there.
    for (Eigen::Index t = 0; t < mesh_->tet_count(); ++t) {
      Vec3 x[4];
      for (int i = 0; i < 4; ++i)
        x[i] = mesh_->points.row(mesh_->tets(t, i)).transpose() + U1.segment<3>(3 * mesh_->tets(t, i));
      if ((x[1] - x[0]).cross(x[2] - x[0]).dot(x[3] - x[0]) > 0) continue;
      const Vec3 c = 0.25 * (mesh_->points.row(mesh_->tets(t, 0)) + mesh_->points.row(mesh_->tets(t, 1)) +
                             mesh_->points.row(mesh_->tets(t, 2)) + mesh_->points.row(mesh_->tets(t, 3)))
                                .transpose();
      std::ostringstream os;
      os << inverted << " inverted tet(s), the first tet " << t << " at (" << c.transpose() << ") mm";
      if (static_cast<double>(inverted) > tolerated) fail(os.str());
      if (inverted_steps_ == 0)
        PROHEART_WARN("mechanics: step " << steps_ + 1 << " (t = " << t1 << " ms): " << os.str()
                                         << " (tolerated: corotational, at most " << p_.max_inverted_fraction
                                         << " of the tets; counted in the summary)");
      ++inverted_steps_;
      max_inverted_ = std::max(max_inverted_, inverted);
      break;
    }
  }
  if (!newmark) {
    V_ = (11.0 * U1 - 18.0 * U_ + 9.0 * Um1_ - 2.0 * Um2_) / (6.0 * dt);
    A_ = (2.0 * U1 - 5.0 * U_ + 4.0 * Um1_ - Um2_) / (dt * dt);
    Um2_ = std::move(Um1_);
    Um1_ = std::move(U_);
  } else {
    const Eigen::VectorXd A1 = a_m * (U1 - U_) - (4.0 / dt) * V_ - A_;
    V_ += 0.5 * dt * (A_ + A1);
    A_ = A1;
    if (impl_->start_steps > 0) {  // Houbolt's history builds up from the Newmark steps
      --impl_->start_steps;
      Um2_ = std::move(Um1_);
      Um1_ = U_;
    }
  }
  U_ = std::move(U1);
  t_ = t1;
  ++steps_;
  return pressures;
}

DynamicsState DynamicsStepper::state() const {
  DynamicsState s;
  s.t_ms = t_;
  s.steps = steps_;
  s.U = U_;
  s.V = V_;
  s.A = A_;
  s.Um1 = Um1_;
  s.Um2 = Um2_;
  s.start_steps = impl_->start_steps;
  s.factorisations = factorisations_;
  s.inverted_steps = inverted_steps_;
  s.max_inverted = max_inverted_;
  return s;
}

void DynamicsStepper::restore(const DynamicsState& s) {
  const Eigen::Index nd = 3 * mesh_->point_count();
  PROHEART_REQUIRE(s.U.size() == nd && s.V.size() == nd && s.A.size() == nd && s.Um1.size() == nd && s.Um2.size() == nd,
                   source_, "checkpoint", "the mechanics state has " << s.U.size() << " dofs, the mesh " << nd);
  if (s.start_steps > 0 && !impl_->newmark) {
    const double dt = p_.dt_ms;
    impl_->newmark = factor_effective(4.0 / (dt * dt), 2.0 / dt, "newmark (houbolt's start)");
  }
  t_ = s.t_ms;
  steps_ = s.steps;
  U_ = s.U;
  V_ = s.V;
  A_ = s.A;
  Um1_ = s.Um1;
  Um2_ = s.Um2;
  impl_->start_steps = s.start_steps;
  factorisations_ = s.factorisations;
  inverted_steps_ = s.inverted_steps;
  max_inverted_ = s.max_inverted;
  rotations_.clear();
}

void write_dynamics_state(h5::File& f, const std::string& g, const DynamicsState& s) {
  f.create_group(g);
  f.write_attribute(g, "t_ms", s.t_ms);
  f.write_attribute(g, "steps", static_cast<std::int64_t>(s.steps));
  f.write_attribute(g, "start_steps", s.start_steps);
  f.write_attribute(g, "factorisations", s.factorisations);
  f.write_attribute(g, "inverted_steps", static_cast<std::int64_t>(s.inverted_steps));
  f.write_attribute(g, "max_inverted", static_cast<std::int64_t>(s.max_inverted));
  ckpt::write(f, g + "/U", s.U);
  ckpt::write(f, g + "/V", s.V);
  ckpt::write(f, g + "/A", s.A);
  ckpt::write(f, g + "/Um1", s.Um1);
  ckpt::write(f, g + "/Um2", s.Um2);
}

DynamicsState read_dynamics_state(const h5::File& f, const std::string& g, Eigen::Index nd) {
  PROHEART_REQUIRE(f.is_group(g), f.name(), g, "missing group: no mechanics state");
  DynamicsState s;
  s.t_ms = f.read_double_attribute(g, "t_ms");
  s.steps = f.read_int_attribute(g, "steps");
  s.start_steps = static_cast<int>(f.read_int_attribute(g, "start_steps"));
  s.factorisations = static_cast<int>(f.read_int_attribute(g, "factorisations"));
  s.inverted_steps = f.read_int_attribute(g, "inverted_steps");
  s.max_inverted = f.read_int_attribute(g, "max_inverted");
  PROHEART_REQUIRE(std::isfinite(s.t_ms) && s.steps >= 0 && s.start_steps >= 0 && s.start_steps <= 2, f.name(), g,
                   "bad mechanics state");
  s.U = ckpt::read_eigen(f, g + "/U", nd);
  s.V = ckpt::read_eigen(f, g + "/V", nd);
  s.A = ckpt::read_eigen(f, g + "/A", nd);
  s.Um1 = ckpt::read_eigen(f, g + "/Um1", nd);
  s.Um2 = ckpt::read_eigen(f, g + "/Um2", nd);
  return s;
}

Points DynamicsStepper::positions() const {
  Points P = mesh_->points;
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    for (int a = 0; a < 3; ++a) P(i, a) += U_[3 * i + a];
  return P;
}

double DynamicsStepper::energy() const {
  return 0.5 * V_.dot(mdiag_.cwiseProduct(V_)) + 0.5 * U_.dot(K_ * U_) + 0.5 * U_.dot(S_.cwiseProduct(U_));
}

std::string DynamicsStepper::describe() const {
  const auto& m = p_.elasticity.material;
  long springs = 0;
  for (Eigen::Index i = 0; i < p_.spring_stiffness.size(); ++i) springs += p_.spring_stiffness[i] > 0;
  std::ostringstream os;
  os << time_scheme_name(p_.scheme) << ", dt " << p_.dt_ms << " ms, " << 3 * mesh_->point_count() << " dofs, "
     << mesh_->tet_count() << " tets, E " << m.E_along_kPa << " / " << m.E_across_kPa << " kPa along / across, nu "
     << m.nu_along << " / " << m.nu_across << ", density " << p_.density_mg_per_mm3 << " mg/mm^3, Rayleigh alpha "
     << p_.rayleigh_alpha_per_ms << " /ms beta " << p_.rayleigh_beta_ms << " ms, " << springs << " spring nodes"
     << (p_.corotational ? ", corotational" : ", linear") << ", " << impl_->effective->backend_name();
  return os.str();
}

Eigen::VectorXd area_springs(const Points& P, const Triangles& tris, double k) {
  PROHEART_REQUIRE(std::isfinite(k) && k >= 0, "scene", "base_stiffness_kPa_per_mm", "must be >= 0, got " << k);
  Eigen::VectorXd s = Eigen::VectorXd::Zero(P.rows());
  for (Eigen::Index t = 0; t < tris.rows(); ++t) {
    const Vec3 a = P.row(tris(t, 0)).transpose(), b = P.row(tris(t, 1)).transpose(), c = P.row(tris(t, 2)).transpose();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    for (int j = 0; j < 3; ++j) s[tris(t, j)] += k * area / 3.0;
  }
  return s;
}

}  // namespace proheart
