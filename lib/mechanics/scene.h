#pragma once
// The mechanics and cardiac-cycle part of a scene (JSON), beside the EP part (ep/scene.h):
// keys, units, defaults and validation (parse_mechanics_scene), and what it builds on a model
// (build_mechanics_setup). Errors are InputError naming the scene file and the key path.
//
// Top-level keys owned here (every one optional; the default in brackets):
//   mechanics   "none" | "passive" | "active", or an object with "model" and the keys below  [none]
//     model                       string  none | passive (no contraction) | active     [active]
//     integrator                  string  houbolt | newmark                            [houbolt]
//     dt_ms                       number  time step, ms, > 0; duration / dt <= 1e7     [2]
//     corotational                bool    per-tet rotation removed: needed under cavity pressures, whose
//                                         follower load drives linear elasticity's rotation modes  [true]
//     max_inverted_fraction       number  corotational: tets that may invert at a step (they push back), in [0, 0.01] [5e-4]
//     length_dependence           number  active stress x clamp(1 + beta (fibre stretch - 1), 0, 2), >= 0 [1.45]
//     E_along_kPa, E_across_kPa   number  Young's moduli along / across the fibre, kPa > 0 [100, 50]
//     nu_along, nu_across         number  Poisson ratios nu_fs, nu_sn, in [0, 0.5)     [0.45, 0.45]
//     G_along_kPa                 number  shear modulus of the fibre planes, kPa; 0 = E_across/(2(1+nu_across)) [0]
//     density_mg_per_mm3          number  mg/mm^3 = g/cm^3, > 0                        [1.06]
//     rayleigh_alpha_per_ms       number  mass-proportional damping, 1/ms, >= 0        [0.01]
//     rayleigh_beta_ms            number  stiffness-proportional damping, ms, >= 0     [10]
//     base_stiffness_kPa_per_mm   number  basal springs per unit base area, kPa/mm, >= 0 [2]
//     sigma0_kPa                  number  contractility (plateau of sigma_c), kPa, >= 0 [100]
//     k_atp_per_ms, k_rs_per_ms   number  contraction / relaxation rates, 1/ms, > 0    [0.05, 0.05]
//     target_ef_percent           number  calibrate sigma0 to this LV EF, % in (0, 100) (needs the cycle) [none]
//     contractility               array   regional factors of sigma0, each {"labels": [..]} (atlas
//                                         zones) or {"aha": [..]} (AHA segments 1-17) or
//                                         {"center": [x,y,z], "radius_mm": r}, with "factor" >= 0
//                                         (0: a scar that does not contract)           [[]]
//   cycle       true | false, or an object (true)                                      [true with mechanics]
//     mode                        string  valves (pressure and flow driven) | schedule [valves]
//     preload                     bool    start in equilibrium under the atrial pressures [true]
//     schedule_ms                 number[4] schedule mode: starts of isovolumetric contraction,
//                                         ejection, isovolumetric relaxation, filling, ms [10, 60, 330, 420]
//     flow_tolerance_mL_per_s     number  flow-reversal threshold of the valves, >= 0  [1]
//     valve_load                  string  where the closed valve plane's load goes: annulus (the
//                                         basal ring) | endocardium (the wall, by area)  [endocardium]
//     lv, rv                      object  the circulation of each ventricle:
//       atrial_mmHg               number  filling pressure, mmHg >= 0                  [LV 10, RV 5]
//       arterial_mmHg             number  valve-opening (diastolic arterial) pressure, mmHg > atrial [LV 80, RV 12]
//       windkessel                bool    eject into a 3-element Windkessel (else at arterial_mmHg) [true]
//       resistance_mmHg_s_per_mL  number  peripheral resistance, > 0                   [LV 1.0, RV 0.1]
//       compliance_mL_per_mmHg    number  arterial compliance, > 0                     [LV 1.5, RV 4]
//       impedance_mmHg_s_per_mL   number  characteristic impedance, >= 0 (0: 2 elements) [LV 0.05, RV 0.02]
// A scene with mechanics runs one heartbeat: the top-level duration_ms defaults to 800 ms then.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mechanics/cycle.h"

namespace proheart {

enum class MechanicsModel { none, passive, active };
/// "none", "passive", "active".
std::string mechanics_model_name(MechanicsModel m);

/// The top-level keys this part owns: "mechanics", "cycle".
const std::set<std::string>& mechanics_scene_keys();

/// One regional contractility factor as given.
struct ContractilityRegion {
  std::string path;                 ///< "mechanics.contractility[i]"
  std::vector<int> labels, aha;     ///< by atlas zone or AHA segment
  bool sphere = false;
  Vec3 center_mm = Vec3::Zero();
  double radius_mm = 0;
  double factor = 1;                ///< multiplier of sigma0, >= 0
};

/// The heart's mechanics defaults (the scene's, listed above): DynamicsParams' defaults with
/// E 100 / 50 kPa, corotational, 5e-4 of the tets allowed to invert, length dependence 1.45.
DynamicsParams heart_dynamics_defaults();

struct MechanicsScene {
  MechanicsModel model = MechanicsModel::none;
  DynamicsParams dynamics = heart_dynamics_defaults();  ///< material, density, damping, integrator, dt, corotational
  ContractionParams contraction;    ///< sigma0 and rates (tet_scale filled by build)
  std::optional<double> target_ef_percent;
  std::vector<ContractilityRegion> contractility;
  bool cycle = false;
  CycleParams cycle_params;
  double base_stiffness_kPa_per_mm = 2.0;
};

/// Validates "mechanics" and "cycle" of `scene` and fills the defaults. InputError(source, key
/// path, ...) for a wrong type, range or combination (e.g. a cycle without mechanics, a target
/// EF without an active cycle).
MechanicsScene parse_mechanics_scene(const nlohmann::json& scene, const std::string& source);

/// Per-tet sigma0 factors (#M) of the scene's contractility regions on a model (later regions
/// override earlier ones where they overlap), or empty when there are none. InputError naming
/// `model_source` if the regions need labels / AHA segments the model lacks or select no tet.
std::vector<double> contractility_scale(const MechanicsScene& scene, const TetMesh& mesh,
                                        const std::vector<int>& labels, const std::vector<int>& aha,
                                        const std::string& model_source, std::vector<std::string>* built = nullptr);

}  // namespace proheart

namespace proheart {

/// What a scene's mechanics built and measured, for the run's summary.
struct MechanicsRun {
  BeatResult beat;
  double sigma0_kPa = 0;                 ///< the contractility used (calibrated or given)
  std::vector<std::string> built;        ///< material, integrator, springs, regions, calibration
  nlohmann::json summary;                ///< mechanics part of summary.json (units in the keys)
};

/// A scene's mechanics at a checkpoint: the calibrated sigma0 (once the calibration is done, a
/// resume does not redo it) and the beat's state (once the beat has started).
struct MechanicsState {
  bool calibrated = false;
  double sigma0_kPa = 0;
  nlohmann::json calibration;     ///< the summary's calibration entry
  std::vector<std::string> calibration_built;
  std::optional<BeatState> beat;
};
void write_mechanics_state(h5::File& f, const std::string& group, const MechanicsState& s);
MechanicsState read_mechanics_state(const h5::File& f, const std::string& group, Eigen::Index nodes, Eigen::Index tets);

/// Builds and runs the scene's mechanics on a heart: material with the model's fibres, basal
/// springs on "base", regional contractility, the cycle; calibrates sigma0 first when the scene
/// has target_ef_percent. `intervals` drive the contraction (ignored when passive).
/// `frame` receives the saved frames; `checkpointing` saves the state after the calibration and
/// during the beat, and resumes from one. InputError for what the model lacks (fibres, surfaces).
MechanicsRun run_mechanics_scene(const MechanicsScene& scene, const HeartGeometry& heart, const Points& fibres,
                                 const std::vector<int>& labels, const std::vector<int>& aha,
                                 const DepolarisationIntervals& intervals, double duration_ms,
                                 double save_interval_ms,
                                 const std::function<void(const BeatFrame&)>& frame = {},
                                 const Checkpointing<MechanicsState>& checkpointing = {});

/// The per-step record as JSON arrays (times_ms, lv/rv volume_mL, pressure_mmHg, arterial_mmHg,
/// phase names): stored in the series' metadata ("cycle"), read back by heart-report.
nlohmann::json beat_record_json(const BeatResult& beat);

}  // namespace proheart
