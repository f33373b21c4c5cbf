#pragma once
// A heartbeat of the electromechanical model (Sermesant's thesis, section 4.1): the contraction
// (mechanics/contraction.h) drives the visco-elastic myocardium (mechanics/dynamics.h) through
// the four phases of the cardiac cycle, per ventricle:
//
//   filling           the atrial pressure on the endocardium (the cavity volume is free)
//   isovol. contr.    the cavity volume held: its Lagrange multiplier is the cavity pressure
//   ejection          the arterial pressure: constant, or a Windkessel coupled implicitly
//   isovol. relax.    the volume held again
//
// Valves (mode "valves", the seed's "natural" boundary conditions): filling -> isovolumetric
// contraction when the flow reverses (the volume starts to fall) while the contraction rises
// (the onset of systole; a dip of late filling's elastic recoil does not close it); -> ejection when the cavity
// pressure exceeds the arterial pressure; -> isovolumetric relaxation when the flow reverses
// again (the volume starts to rise); -> filling when the pressure falls below the atrial one.
// Mode "schedule" (the seed's first version, an ECG-like timing): the phases start at given
// times. The cavity volumes are those of lib/analysis (endocardium closed at the base by a fan
// cap over each valve opening), so the report measures the same volumes. The cavity pressure
// pushes on the endocardium, and the closed valve plane's equal and opposite load is spread
// over the cavity's wall by area (CycleParams::valve_load endocardium, the default: the chordae
// carry the leaflets' load to the papillary muscles, and the base is free to descend, LV EF
// 43.6 % on the sample heart) or carried by the basal ring around the opening (annulus: the base
// nodes within 1.5 opening radii, by area; EF 35.6 %): the pressure exerts no net force on the
// heart. (Pushing only on the open endocardium drives the
// whole heart toward the apex against the basal springs, 27 N at 100 mmHg on the sample heart;
// loading the rim of the opening with the cap's share of dV/dx concentrates that load on one
// line of nodes: both invert basal tets.) The isovolumetric constraint uses the exact dV/dx.
// Pressures are in kPa (1 mmHg = 0.133322 kPa).
//
// Basal springs (the seed's fibrous valve structure) hold the base.
//
// Windkessel (per ventricle, optional): 3 elements, characteristic impedance Zc, peripheral
// resistance R, compliance C; outflow Q = -dV/dt (mm^3/ms), arterial pressure p_a:
//   C dp_a/dt = Q - p_a / R,   p_cavity = p_a + Zc Q     (Zc = 0: the 2-element model)
// written backward-Euler over a step, it is one linear equation between the cavity's volume
// change and its pressure, solved with the step (a CavityCoupling with c > 0): no lag, no
// step limit from the circulation.

#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "analysis/cavity_volume.h"
#include "core/checkpoint.h"
#include "mechanics/contraction.h"
#include "mechanics/dynamics.h"

namespace proheart {

constexpr double kPaPerMmHg = 0.133322;

enum class CyclePhase { filling, isovolumetric_contraction, ejection, isovolumetric_relaxation };
/// "filling", "isovolumetric_contraction", "ejection", "isovolumetric_relaxation".
std::string phase_name(CyclePhase p);

/// The circulation seen by one ventricle.
struct VentricleCircuit {
  double atrial_kPa = 10 * kPaPerMmHg;    ///< filling pressure (kPa): LV 10 mmHg, RV 5 mmHg
  double arterial_kPa = 80 * kPaPerMmHg;  ///< valve-opening arterial pressure (kPa): LV 80, RV 12 mmHg
  bool windkessel = true;                 ///< ejection into a Windkessel (else at arterial_kPa)
  /// Peripheral resistance (kPa ms/mm^3): LV 1.0 mmHg s/mL = 0.133 kPa ms/mm^3, RV a tenth.
  double resistance_kPa_ms_per_mm3 = 1.0 * kPaPerMmHg;
  /// Compliance (mm^3/kPa): LV 1.5 mL/mmHg = 11,250 mm^3/kPa, RV 4 mL/mmHg.
  double compliance_mm3_per_kPa = 1500.0 / kPaPerMmHg;
  /// Characteristic impedance (kPa ms/mm^3): 0.05 mmHg s/mL; 0 = 2-element Windkessel.
  double impedance_kPa_ms_per_mm3 = 0.05 * kPaPerMmHg;
};

VentricleCircuit default_rv_circuit();

struct CycleParams {
  enum class Mode { valves, schedule } mode = Mode::valves;
  VentricleCircuit lv;
  VentricleCircuit rv = default_rv_circuit();
  /// mode schedule: start times (ms) of isovolumetric contraction, ejection, isovolumetric
  /// relaxation and filling again, increasing (the same for both ventricles).
  std::array<double, 4> schedule_ms{10, 60, 330, 420};
  /// Equilibrium under the atrial pressures before the beat (the model's mesh is then the
  /// unloaded shape); false: start at rest from the mesh with the pressures applied suddenly.
  bool preload = true;
  /// Corotational preload: time (ms) the model settles under the atrial pressures (damped,
  /// no contraction) before the beat starts, from the linear static solution to the
  /// corotational equilibrium.
  double settle_ms = 100;
  /// Where the closed valve plane's load (equal and opposite to the pressure's net force on the
  /// open endocardium) goes: `annulus`, the basal ring around the opening (the fibrous
  /// skeleton), or `endocardium`, spread over the cavity's wall by area (the chordae carry the
  /// leaflets' load to the papillary muscles in the wall), which leaves the base free to descend.
  enum class ValveLoad { annulus, endocardium } valve_load = ValveLoad::endocardium;
  /// Flow-reversal threshold for the valves (mm^3/ms): dV/dt must pass it to count.
  double flow_tolerance_mm3_per_ms = 1e-3;
};

/// What a heartbeat needs of the heart model (plain data: lib/mechanics cannot see lib/io).
struct HeartGeometry {
  const TetMesh* mesh = nullptr;
  /// "lv_endo" (required for a cycle), "rv_endo" (optional), "base" (the basal springs).
  std::map<std::string, Triangles> surfaces;
  std::string source = "model";  ///< for messages
};

struct BeatState;

struct BeatSettings {
  double duration_ms = 800;          ///< one heartbeat (ms)
  double save_interval_ms = 10;      ///< frames (displacement, sigma_c) every interval; 0: none
  bool cycle = true;                 ///< phases and pressures; false: no pressure, free cavities
  bool active = true;                ///< contraction on (false: passive mechanics)
  double base_stiffness_kPa_per_mm = 2.0;  ///< basal springs per unit area of the base (kPa/mm)
  bool progress = false;
  /// Stop when the LV enters isovolumetric relaxation (its smallest volume is then known): the
  /// ejection-fraction calibration runs only that far.
  bool stop_after_lv_ejection = false;
  /// Checkpoints of the beat (core/checkpoint.h); a resumed beat skips the preload.
  Checkpointing<BeatState> checkpointing;
};

/// One saved frame of a beat.
struct BeatFrame {
  double time_ms = 0;
  Points displacement;          ///< #N by 3 (mm)
  std::vector<double> sigma_kPa;  ///< #M active stress (kPa)
};

/// Per-step record of a beat (index k: the state after step k; entry 0 is the start).
struct BeatResult {
  std::vector<double> times_ms;
  std::vector<double> lv_volume_mm3, rv_volume_mm3;     ///< rv empty without rv_endo
  std::vector<double> lv_pressure_kPa, rv_pressure_kPa;
  std::vector<double> lv_arterial_kPa, rv_arterial_kPa; ///< Windkessel state (or the constant)
  std::vector<CyclePhase> lv_phase, rv_phase;
  std::vector<double> mean_sigma_kPa;                   ///< volume-weighted mean active stress
  /// Times (ms) at which each ventricle entered each phase, in order: "lv: ejection" -> ...
  std::vector<std::pair<double, std::string>> transitions;
  long steps = 0;
  int factorisations = 0;
  long steps_with_inverted_tets = 0, max_inverted_tets = 0;  ///< tolerated inversions (corotational)
  double wall_ms = 0;
  double lv_ef_percent = 0, rv_ef_percent = 0;          ///< (max V - min V) / max V over the beat
  std::string describe;                                 ///< the stepper's describe()
};

/// A beat at the end of a step (a checkpoint): the integrator's history, sigma_c, each
/// ventricle's phase, pressures and Windkessel state, the record so far and the save clock.
/// The cavity volumes, their gradients and loads are measured again from the displacement.
struct BeatState {
  long step = 0;                  ///< beat steps done (after the preload)
  double next_save_ms = 0;
  DynamicsState stepper;
  std::vector<double> sigma_kPa;  ///< #M, empty for a passive beat
  struct Ventricle {
    int phase = 0;                ///< CyclePhase
    double pressure_kPa = 0, arterial_kPa = 0, held_volume_mm3 = 0;
  };
  std::vector<Ventricle> ventricles;  ///< lv, then rv if the model has one
  BeatResult record;              ///< times, volumes, pressures, phases, transitions so far
};

/// Writes `s` into `group` of a checkpoint file / reads it back (InputError naming the file and
/// dataset for a missing or mis-sized entry).
void write_beat_state(h5::File& f, const std::string& group, const BeatState& s);
BeatState read_beat_state(const h5::File& f, const std::string& group, Eigen::Index nodes, Eigen::Index tets);

/// Runs one beat. `frame` (if set) receives each saved frame as it is made (stream it to a
/// series). Throws InputError for missing surfaces or bad parameters, NumericalError on blow-up.
BeatResult run_beat(const HeartGeometry& heart, const DynamicsParams& dynamics, const ContractionParams& contraction,
                    const DepolarisationIntervals& intervals, const CycleParams& cycle, const BeatSettings& settings,
                    const std::function<void(const BeatFrame&)>& frame = {});

/// sigma0 (kPa) that makes the LV ejection fraction of run_beat equal `target_ef_percent`
/// within `tol_points`, by a secant search on sigma0 bracketed by bisection (EF rises with
/// sigma0). `contraction.sigma0_kPa` is the first guess. A beat that fails numerically (more
/// inverted tets than the tolerance) counts as too strong: the search stays below the smallest
/// failing sigma0 (a dilated, thin-walled heart fails at the default sigma0 yet reaches a low
/// EF below it). Returns the calibrated value and the EF reached (through `ef_reached`);
/// InputError if the target cannot be reached below `sigma0_max_kPa`, or before the mechanics
/// fails.
double calibrate_sigma0(const HeartGeometry& heart, const DynamicsParams& dynamics, ContractionParams contraction,
                        const DepolarisationIntervals& intervals, const CycleParams& cycle, BeatSettings settings,
                        double target_ef_percent, double tol_points = 0.5, double* ef_reached = nullptr,
                        int* runs = nullptr, double sigma0_max_kPa = 2000);

}  // namespace proheart
