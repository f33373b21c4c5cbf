#pragma once
// The dynamic integrator of the myocardium, shared by the cardiac cycle and the segmentation
// (DESIGN.md: one dynamic integrator, two users):
//
//   M U'' + C U' + K U = F_ext + F_active(sigma_c) + sum_j p_j g_j
//
// on P1 tets: M the lumped mass (density), C = alpha M + beta K Rayleigh damping, K the
// transversely isotropic stiffness (fem/elasticity.h) plus springs that pull chosen nodes back
// to their rest position (the valve annuli), F_active the nodal loads of the contraction stress
// sigma_c f f^T. Each step may couple cavities through their pressure p_j (kPa), an unknown of
// the step: the load p_j h_j (h_j the force of a unit pressure on the cavity's wall; by default
// g_j = dV_j/dx, the pressure's force on a closed cavity) and one scalar equation per cavity,
// g_j . (U_{n+1} - U_n) + c_j p_j = d_j:
//   c = 0, d = V_target - V_n     isovolumetric phase: p is the Lagrange multiplier (the cavity
//                                 pressure that holds the volume, as the seed estimates it)
//   c > 0                         a Windkessel written implicitly (see mechanics/cycle.h)
// The pressures are solved through the Schur complement of the factored effective matrix:
// U = Y + sum_j p_j W_j with A Y = b, A W_j = h_j (one multi-column solve), then a k by k
// system. So the constraint set can change from phase to phase with no refactorisation: the
// effective matrix is factored once per run, and again only if dt changes.
//
// Schemes (dt the step):
//   houbolt  the seed's: U'' = (2U_{n+1} - 5U_n + 4U_{n-1} - U_{n-2}) / dt^2,
//            U' = (11U_{n+1} - 18U_n + 9U_{n-1} - 2U_{n-2}) / (6 dt);
//            A = 2M/dt^2 + 11C/(6dt) + K; second order, unconditionally stable, damps the modes
//            above 1/dt (numerical dissipation). Started from (U0, V0, A0) by Taylor:
//            U_{-1} = U0 - dt V0 + dt^2/2 A0, U_{-2} = U0 - 2dt V0 + 2dt^2 A0.
//   newmark  average acceleration (beta 1/4, gamma 1/2): A = 4M/dt^2 + 2C/dt + K; second order,
//            unconditionally stable, conserves the energy of undamped linear systems.
// Corotational option: the internal force is f(U) = sum_t R_t K_t (R_t^T x_t - X_t) (per-tet
// rotation removed), linearised about U_n with the rest stiffness: f(U_{n+1}) ~ f(U_n) +
// K (U_{n+1} - U_n), so the factored matrix stays the same (the correction goes to the right
// side). The active stress then acts along the rotated fibre.
// Units: mm, ms, kPa; masses mg (density mg/mm^3 = g/cm^3), forces mN (kPa mm^2).
// Stability: every step checks that U is finite and that no tet is inverted; a failure is a
// NumericalError naming the step, the time and a smaller step to try. Nothing NaN is returned.

#include <memory>
#include <string>
#include <vector>

#include "fem/elasticity.h"
#include "fem/sparse_solver.h"

namespace proheart {

/// The integrator's state at the end of a step (a checkpoint, core/checkpoint.h): the time and
/// the history the next step needs (Houbolt: U_n, U_{n-1}, U_{n-2}; Newmark: U, V, A), the
/// Newmark start steps left, and the counters of the summary. The per-tet rotations are
/// recomputed from U at the start of each step, and the factors from the parameters.
struct DynamicsState {
  double t_ms = 0;
  long steps = 0;
  Eigen::VectorXd U, V, A, Um1, Um2;  ///< 3N each
  int start_steps = 0;                ///< Newmark steps left before Houbolt takes over
  int factorisations = 0;
  long inverted_steps = 0, max_inverted = 0;
};

namespace h5 {
class File;
}
/// Writes `s` into `group` of a checkpoint file / reads it back (InputError naming the file and
/// dataset for a missing or mis-sized entry; `dofs` = 3N).
void write_dynamics_state(h5::File& f, const std::string& group, const DynamicsState& s);
DynamicsState read_dynamics_state(const h5::File& f, const std::string& group, Eigen::Index dofs);

enum class TimeScheme { houbolt, newmark };
/// "houbolt" / "newmark"; parse_time_scheme is its inverse (InputError naming `source`, "integrator").
std::string time_scheme_name(TimeScheme s);
TimeScheme parse_time_scheme(const std::string& name, const std::string& source = "scene");

struct DynamicsParams {
  ElasticityParams elasticity;        ///< material (kPa), per-tet fibres and stiffness scales
  double density_mg_per_mm3 = 1.06;   ///< myocardium density (mg/mm^3 = g/cm^3, > 0)
  double rayleigh_alpha_per_ms = 0.01;  ///< mass-proportional damping alpha (1/ms, >= 0)
  double rayleigh_beta_ms = 10.0;       ///< stiffness-proportional damping beta (ms, >= 0)
  TimeScheme scheme = TimeScheme::houbolt;
  double dt_ms = 2.0;                 ///< time step (ms, > 0): a heartbeat's EF within 0.15 points of dt 0.5 (scripts/bench/results/cycle.md)
  bool corotational = false;          ///< per-tet rotation removed before the linear law
  /// Length dependence beta of the active stress: sigma_c is scaled by
  /// clamp(1 + beta (lambda_f - 1), 0, 2), lambda_f = |F f| the tet's fibre stretch (the
  /// Frank-Starling length-tension relation; Hunter, McCulloch & ter Keurs 1998 use 1.45).
  /// 0: the seed's law, the stress independent of the fibre length.
  double length_dependence = 0.0;
  /// Corotational only: the fraction of tets (in [0, 0.01]) that may be inverted at a step
  /// before the run stops. The corotational force of an inverted tet (polar decomposition with
  /// the sign fixed) pushes it back, so an isolated sliver of a coarse mesh (a flat tet at the
  /// RV's basal corner, one tet through the wall) can invert for a few steps and recover; each
  /// such step is counted and the first one logged with its place. Linear elasticity has no
  /// such restoring force: there any inverted tet stops the run.
  double max_inverted_fraction = 0.0;
  /// #N per-node stiffness (mN/mm = kPa mm, >= 0) of a spring to the node's rest position, or
  /// empty (no springs). Without springs nothing holds the rigid motions but inertia.
  Eigen::VectorXd spring_stiffness;
};

/// One cavity's coupling for a step (see the file comment).
struct CavityCoupling {
  Eigen::VectorXd g;  ///< 3N: dV/dx at the current configuration (mm^2), interleaved dofs
  /// 3N: the nodal force of a unit pressure (mm^2), or empty: g. A heart's cavity pressure acts
  /// on its endocardium only (the valve plane is not tissue), so its h is the endocardium's
  /// area vectors while g, the volume's gradient, also moves with the cap over the base.
  Eigen::VectorXd h;
  double c = 0;       ///< compliance of the coupling (mm^3/kPa, >= 0); 0 = volume held
  double d = 0;       ///< right side (mm^3)
};

class DynamicsStepper {
 public:
  /// Assembles M, K, the springs and the effective matrix and factors it (CHOLMOD). Throws
  /// InputError (naming `source` and the field) for a bad mesh, material or parameter.
  DynamicsStepper(const TetMesh& mesh, const DynamicsParams& params, const std::string& source = "mesh");
  ~DynamicsStepper();
  DynamicsStepper(const DynamicsStepper&) = delete;
  DynamicsStepper& operator=(const DynamicsStepper&) = delete;

  /// Starts at time t_ms from displacement U0 and velocity V0 (3N each, mm and mm/ms; empty =
  /// zero) under the total load F0 (3N, mN, the loads at t0, active stress included): the
  /// acceleration A0 = M^-1 (F0 - C V0 - f(U0)) gives the Houbolt history or Newmark's A0.
  void start(double t_ms, const Eigen::VectorXd& U0 = {}, const Eigen::VectorXd& V0 = {},
             const Eigen::VectorXd& F0 = {});

  /// Linear static equilibrium (K + S) U = F + sum_j p_j h_j (K + springs factored on first
  /// use) with the couplings' equations about U = 0; returns U and the pressures. For a
  /// preload. (Corotational: the linear solution; fixed-point iterations on the corotational
  /// force diverge through the nearly free rigid rotations of a heart held only at its base, so
  /// the dynamic steps, started by Newmark out of equilibrium, settle the difference.)
  Eigen::VectorXd solve_static(const Eigen::VectorXd& F, const std::vector<CavityCoupling>& couplings,
                               std::vector<double>& pressures);

  /// One step from t to t + dt under the external load F (3N, mN, at t + dt; empty = none),
  /// the active stress `sigma_kPa` (#M at t + dt; nullptr = none; needs fibres) and the
  /// couplings (their g at the current configuration). Returns the cavity pressures (kPa),
  /// one per coupling. Throws NumericalError on blow-up or an inverted tet.
  std::vector<double> step(const Eigen::VectorXd& F, const std::vector<double>* sigma_kPa,
                           const std::vector<CavityCoupling>& couplings);

  /// The state to checkpoint, and its restore (same mesh and parameters: the factors are not in
  /// the state; a restore in Houbolt's Newmark start factors Newmark's matrix if needed).
  DynamicsState state() const;
  void restore(const DynamicsState& s);

  double time_ms() const { return t_; }
  long steps() const { return steps_; }
  const Eigen::VectorXd& displacement() const { return U_; }  ///< 3N (mm)
  const Eigen::VectorXd& velocity() const { return V_; }      ///< 3N (mm/ms)
  /// Current positions X + U (#N by 3, mm).
  Points positions() const;
  /// Kinetic + elastic (linear: U^T K U / 2, springs included) energy (mN mm = uJ).
  double energy() const;
  /// The per-tet rotations of the last corotational force evaluation (empty if not corotational).
  const std::vector<Mat3>& rotations() const { return rotations_; }
  const Eigen::VectorXd& lumped_mass() const { return mass_; }  ///< #N (mg)
  const SparseMatrix& stiffness() const { return K_; }          ///< 3N by 3N, springs excluded
  const P1Geometry& geometry() const { return geo_; }
  const DynamicsParams& params() const { return p_; }
  /// Steps that ended with inverted tets tolerated by max_inverted_fraction, and the most at once.
  long steps_with_inverted_tets() const { return inverted_steps_; }
  long max_inverted_tets() const { return max_inverted_; }
  /// Factorisations done so far (1 per dt, plus 1 for a static solve).
  int factorisations() const { return factorisations_; }
  /// One line: scheme, dt, dofs, material, damping, springs, corotational, backend.
  std::string describe() const;

  /// Nodal loads of the active stress at the current configuration (3N, mN), as step() adds them.
  Eigen::VectorXd active_forces(const std::vector<double>& sigma_kPa) const;

 private:
  std::unique_ptr<SparseSpdSolver> factor_effective(double a_m, double a_c, const std::string& what);

  struct Impl;
  std::unique_ptr<Impl> impl_;
  const TetMesh* mesh_;
  DynamicsParams p_;
  std::string source_;
  P1Geometry geo_;
  Eigen::VectorXd mass_;   ///< #N lumped mass (mg)
  Eigen::VectorXd mdiag_;  ///< 3N lumped mass per dof (mg)
  SparseMatrix K_;         ///< elastic stiffness (3N)
  Eigen::VectorXd S_;      ///< 3N spring stiffness per dof
  double t_ = 0;
  long steps_ = 0;
  int factorisations_ = 0;
  long inverted_steps_ = 0, max_inverted_ = 0;
  Eigen::VectorXd U_, V_, A_, Um1_, Um2_;
  std::vector<Mat3> rotations_;
};

/// Per-node spring stiffness (#N, mN/mm) of `stiffness_kPa_per_mm` (kPa/mm, a stiffness per
/// unit area) spread over the triangles `tris` (each node gets its third of the area of the
/// triangles around it), at positions `P`. For basal springs: the `base` surface of a model.
Eigen::VectorXd area_springs(const Points& P, const Triangles& tris, double stiffness_kPa_per_mm);

}  // namespace proheart
