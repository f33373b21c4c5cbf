#pragma once
// Monodomain simulation of the seed's simplified Aliev-Panfilov model on P1 tetrahedra:
//
//   M du/dt = -K u + M (f(u, z) + I_stim),   dz/dt = g(u, z)
//
// with M the lumped mass, K the anisotropic stiffness (fem/p1.h, D = d0 (r I + (1-r) f f^T) per
// tet, d0 in mm^2 per model time unit), f, g the reaction terms of ep/aliev_panfilov.h and
// zero-flux boundaries. Inputs and outputs are in ms (converted at the edge with
// ApUnits::ms_per_unit); u stays dimensionless (V_mV = ApUnits::to_mV(u)).
//
// Schemes (dt is the step of all of them):
//   forward_euler  explicit; stable for dt < 2 / (lambda_max(M^-1 K) + L_reaction)
//   rk4            the seed's explicit RK4; stable for dt < 2.785 / (lambda_max + L_reaction)
//   semi_implicit  IMEX Euler: (M + dt K) u' = M (u + dt (f + I)), z explicit; the explicit
//                  reaction needs dt < 2 / L_reaction
//   strang         Strang splitting: reaction half step (explicit midpoint sub-steps of at most
//                  reaction_substep model units), diffusion step theta-scheme
//                  (M + theta dt K) u' = (M - (1-theta) dt K) u (theta = 1/2: Crank-Nicolson),
//                  reaction half step
// The implicit systems are solved by warm-started Jacobi-CG (default) or a factor computed once
// (EpLinearSolver).
// A step above an explicit bound is refused (InputError, field "dt_ms", with the safe step);
// NaN, Inf or runaway values stop the run with a NumericalError naming the step and a smaller
// step. No NaN is ever returned.

#include <string>
#include <vector>

#include "core/checkpoint.h"
#include "ep/aliev_panfilov.h"
#include "fem/p1.h"
#include "fem/jacobi_pcg.h"
#include "fem/sparse_solver.h"

namespace proheart {

/// A current injected into nodes: du/dt += amplitude while active (model units of u per model
/// time unit). Pulses [onset + j period, onset + j period + duration) for j < count; a pulse
/// shorter than the step injects the same total charge (amplitude times its overlap with the step).
struct Stimulus {
  std::string name;          ///< for messages ("lv_septal", "s2", ...)
  std::vector<int> nodes;    ///< node indices
  double onset_ms = 0;       ///< start of the first pulse (ms)
  double duration_ms = 2.0;  ///< pulse length (ms, > 0)
  double amplitude = 1.0;    ///< du/dt added (per model time unit, > 0)
  double period_ms = 0;      ///< pacing period (ms); 0 = single pulse
  int count = 1;             ///< number of pulses when period_ms > 0
};

enum class EpScheme { forward_euler, rk4, semi_implicit, strang };
/// Solver of the implicit diffusion systems (semi_implicit, strang).
///   cg       Jacobi-preconditioned conjugate gradients warm-started from the current u
///            (relative residual cg_rel_tol): M + theta dt K is close to M, a few iterations per step
///   cholmod  factored once (CHOLMOD simplicial LL^T, else Eigen's SimplicialLDLT), two
///            triangular solves per step through the ~10x fill of the factor
enum class EpLinearSolver { cg, cholmod };
/// "cg" or "cholmod"; parse_linear_solver is its inverse (InputError otherwise).
std::string linear_solver_name(EpLinearSolver s);
EpLinearSolver parse_linear_solver(const std::string& name, const std::string& source = "scene");
/// "forward_euler", "rk4", "semi_implicit", "strang".
std::string scheme_name(EpScheme s);
/// Inverse of scheme_name (also accepts "euler", "imex", "splitting"); InputError otherwise.
EpScheme parse_scheme(const std::string& name, const std::string& source = "scene");

/// Most time steps a run may take (duration_ms / dt_ms): beyond it a run would not end in any
/// useful time (and the step count overflows a long past ~9e18).
inline constexpr double kEpMaxSteps = 1e8;

struct MonodomainParams {
  AlievPanfilovParams model;
  ApUnits units;
  Conductivity conductivity;  ///< d0 (mm^2 per model unit), r, per-tet fibres and scales
  EpScheme scheme = EpScheme::semi_implicit;
  double dt_ms = 0.25;        ///< time step (ms)
  double theta = 0.5;         ///< strang: diffusion theta (0.5 Crank-Nicolson, 1 backward Euler)
  double reaction_substep = 0.05;  ///< strang: largest reaction sub-step (model units)
  EpLinearSolver linear_solver = EpLinearSolver::cg;  ///< semi_implicit, strang
  /// cg: relative residual at which a solve stops. 1e-7 changes activation times by ~4e-5 ms
  /// (RMS, sample heart, Strang 0.5 ms) against the factor, 4 orders below the step's error.
  double cg_rel_tol = 1e-7;
};

/// Everything a run needs to go on from the end of a step (a checkpoint, core/checkpoint.h):
/// the fields, the event maps and counts, the frames and probes recorded so far, the time. The
/// stimulus current of a step is a function of its time alone (no other bookkeeping), and the
/// CG solves are warm-started from u, so u and z are the whole state of every scheme.
struct EpState {
  long step = 0;                 ///< steps done (the next step starts at step * dt_ms)
  double time_ms = 0;            ///< step * dt_ms (for messages)
  bool finished = false;         ///< the run is complete (the result is all here)
  Eigen::VectorXd u, z;          ///< #N (model units)
  std::vector<double> activation_ms, repolarisation_ms;  ///< #N, -1 not yet
  std::vector<int> activation_count;                     ///< #N
  std::vector<double> frame_times_ms;
  std::vector<std::vector<float>> frames_u;
  std::vector<double> probe_times_ms;
  std::vector<std::vector<double>> probe_u;
  double next_save_ms = 0;
  double max_abs_u = 0;
  long cg_iterations = 0, cg_solves = 0;  ///< since the start of the run
  double wall_ms = 0;                     ///< stepping time before the checkpoint
};

/// Writes `s` into `group` of a checkpoint file / reads it back (InputError naming the file and
/// dataset for a missing or mis-sized entry; `nodes` is the mesh's node count).
void write_ep_state(h5::File& f, const std::string& group, const EpState& s);
EpState read_ep_state(const h5::File& f, const std::string& group, Eigen::Index nodes);

struct EpRunSettings {
  double duration_ms = 500;        ///< simulated time (ms)
  std::vector<Stimulus> stimuli;
  double save_interval_ms = 0;     ///< > 0: store u every interval (frames); 0: none
  std::vector<int> probes;         ///< nodes whose u is recorded at every step
  bool progress = false;           ///< progress line on stderr
  /// Stop early, once every one of these nodes has activated (empty: run for duration_ms).
  std::vector<int> stop_when_activated;
  /// Checkpoints every interval of simulated time, and a resume from one (its state is
  /// `finished` once the run is complete: run() then returns its result without a step).
  Checkpointing<EpState> checkpointing;
};

/// Per-node maps in ms; -1 where the event did not happen within the run.
struct EpResult {
  std::vector<double> activation_ms;      ///< first upward crossing of threshold (interpolated)
  std::vector<double> repolarisation_ms;  ///< first downward crossing after the activation
  std::vector<double> apd_ms;             ///< repolarisation - activation
  std::vector<int> activation_count;      ///< number of upward crossings (beats, rotations)
  std::vector<double> frame_times_ms;     ///< times of frames_u (ms)
  std::vector<std::vector<float>> frames_u;  ///< u (model units) per frame, #N each
  std::vector<double> probe_times_ms;
  std::vector<std::vector<double>> probe_u;  ///< [probe][sample] u
  long steps = 0;
  double wall_ms = 0;                     ///< time spent stepping (ms)
  double max_abs_u = 0;                   ///< largest |u| seen (boundedness)
  double mean_linear_iterations = 0;      ///< cg: mean iterations per implicit solve
};

class MonodomainSolver {
 public:
  /// Assembles M and K, computes the explicit bounds and factors what the scheme needs. Throws
  /// InputError (naming `source` and the field) for bad meshes, fibres or parameters, and for a
  /// dt above the scheme's stability bound.
  MonodomainSolver(const TetMesh& mesh, const MonodomainParams& params,
                   const std::string& source = "mesh");
  ~MonodomainSolver();
  MonodomainSolver(const MonodomainSolver&) = delete;
  MonodomainSolver& operator=(const MonodomainSolver&) = delete;

  /// Runs from rest (u = z = 0), or from settings.checkpointing.resume. Throws InputError for
  /// bad stimuli, NumericalError on blow-up.
  EpResult run(const EpRunSettings& settings) const;

  /// Largest eigenvalue of M^-1 K (per model unit), power-iteration estimate.
  double diffusion_spectral_radius() const { return lambda_; }
  /// Stable step (ms) of an explicit or IMEX scheme for this mesh (+inf for strang).
  double stable_dt_ms(EpScheme scheme) const;
  const Eigen::VectorXd& lumped_mass() const { return mass_; }
  const MonodomainParams& params() const { return p_; }
  /// One line: scheme, dt, nodes, tets, d0, r, lambda, bound, solver backend.
  std::string describe() const;

 private:
  struct Work;
  MonodomainParams p_;
  std::string source_;
  Eigen::Index n_ = 0, m_ = 0;
  Eigen::VectorXd mass_;
  SparseMatrixRM minv_k_;  ///< -M^-1 K (explicit schemes), row-major for the mat-vec
  SparseMatrixRM rhs_b_;   ///< strang: M - (1 - theta) dt K
  std::unique_ptr<SparseSpdSolver> solver_;  ///< cholmod
  std::unique_ptr<JacobiPcg> cg_;            ///< cg (holds its work vectors: run() is not reentrant)
  double lambda_ = 0, lambda_upper_ = 0;
};

/// Explicit stable step (model units) of forward Euler (factor 2) or RK4 (2.785) for a
/// diffusion spectral radius `lambda` (per model unit) and the model's reaction stiffness.
double explicit_stable_step(double lambda, const AlievPanfilovParams& model, EpScheme scheme);

}  // namespace proheart
