#pragma once
// The electrophysiology part of a scene (JSON): its keys, units, defaults and validation
// (parse_ep_scene), and what it builds on a model (build_ep_setup): the monodomain or eikonal
// parameters, the stimuli (Durrer sites, pathologies, extra stimuli) and the list of what was
// built. Every tool (and the Python module) reads scenes through these, so they read them the
// same way. Errors are InputError naming the scene file and the key path ("stimuli[0].onset_ms")
// or the model file and its dataset.
//
// Top-level EP keys (every one optional; the default in brackets):
//   ep_model             string   "aliev-panfilov" | "eikonal" (activation only) | "none"  [aliev-panfilov]
//   scheme               string   forward_euler | rk4 | semi_implicit | strang (also euler, imex,
//                                 splitting)                                               [strang]
//   dt_ms                number   time step, ms, > 0; duration_ms / dt_ms <= kEpMaxSteps (1e8, ep/monodomain.h) [0.5]
//   duration_ms          number   simulated time, ms, > 0                                   [500]
//   apd_ms               number   target APD50, ms, > 0: sets ms per model unit from the 0D model
//                                 (not with ms_per_unit)                                    [300]
//   ms_per_unit          number   ms per model time unit, > 0 (not with apd_ms)     [from apd_ms]
//   cv_mm_per_ms         number   target velocity along the fibres, mm/ms, > 0              [0.6]
//   cv_across_mm_per_ms  number   target velocity across, mm/ms, in (0, cv_mm_per_ms] [cv sqrt(r)]
//   r                    number   conductivity ratio across/along, in (0, 1]                [0.25]
//   calibrate            bool     calibrate d0 and r for the mesh's mean edge, scheme and dt
//                                 (aliev-panfilov; not true with d0)                        [true]
//   calibration_mesh     string   cable: on Kuhn-split structured cables (planar fronts right on
//                                 structured meshes; +40 % across on Mesh_3's at 4 mm); slab: on a
//                                 box meshed as the models are (CGAL Mesh_3, the mean edge of the
//                                 model: planar fronts right within 3 %, but hearts slower; see
//                                 ep/cv_calibration.h)                                     [cable]
//   d0                   number   explicit d0, mm^2 per model time unit, > 0: no calibration [none]
//   linear_solver        string   cg | cholmod (implicit schemes)                           [cg]
//   eikonal_curvature_mm2_per_ms  number  eikonal: diffusivity d of the eikonal-diffusion
//                                 (curvature) correction, mm^2/ms, >= 0; 0: the plain eikonal
//                                 (ep/eikonal.h; the continuum value of the Aliev-Panfilov front
//                                 is 0.442 at 0.6 mm/ms, APD 300 ms, and scales as cv^2)    [0]
//   default_sites        bool     Durrer-like LV/RV endocardial sites from lv_endo/rv_endo [true]
//   stimuli              array    extra stimuli, each an object:                            [[]]
//     name               string   for messages and the built list                 ["stimuli[i]"]
//     nodes              int[]    node indices in [0, #nodes) (not with center/radius_mm)
//     center             [x,y,z]  sphere centre, mm (required without nodes)
//     radius_mm          number   sphere radius, mm, > 0                                    [4]
//     onset_ms           number   first pulse, ms, >= 0                                     [0]
//     duration_ms        number   pulse length, ms, > 0                                     [4]
//     amplitude          number   du/dt per model time unit, > 0                            [1]
//     period_ms          number   pacing period, ms, >= 0 (0: one pulse; > duration_ms)     [0]
//     count              int      pulses when period_ms > 0, >= 1                           [1]
//   pathologies          array    each an object with "type" and the keys of that type:     [[]]
//     scar               labels (int[], per-tet labels) or center ([x,y,z] mm) + radius_mm (> 0,
//                        [5]); conductivity_factor (>= 0, [0]: non-conducting; (0,1): slowed)
//     ablation           labels or center + radius_mm ([5]); conductivity 0 (an RF lesion)
//     ectopic            center + radius_mm ([4]); onset_ms (>= 0, [0]), duration_ms (> 0, [4]),
//                        amplitude (> 0, [1])
//     lbbb, rbbb         no keys: the LV (RV) default sites are removed
//   outputs              object   { save_interval_ms: u frames every this many ms, >= 0; 0: maps
//                                 only [5] }
// Keys not listed are errors, except those another module owns (parse_ep_scene's other_keys:
// lib/mechanics passes its "mechanics", "cycle", ...).

#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scene_json.h"
#include "ep/cv_calibration.h"
#include "ep/eikonal.h"
#include "ep/monodomain.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

enum class EpModelKind { aliev_panfilov, eikonal, none };
/// "aliev-panfilov", "eikonal", "none".
std::string ep_model_name(EpModelKind m);

/// The top-level keys the EP scene owns (ep_model, scheme, dt_ms, ..., outputs).
const std::set<std::string>& ep_scene_keys();

/// One entry of "stimuli" as given (geometry-free).
struct EpSceneStimulus {
  std::string path;            ///< "stimuli[i]", for messages
  std::string name;            ///< default: path
  std::vector<int> nodes;      ///< explicit nodes (has_nodes), else the sphere below
  bool has_nodes = false;
  Vec3 center_mm = Vec3::Zero();
  double radius_mm = 4;
  double onset_ms = 0, duration_ms = 4, amplitude = 1, period_ms = 0;
  int count = 1;
};

enum class PathologyType { scar, ablation, ectopic, lbbb, rbbb };
/// "scar", "ablation", "ectopic", "lbbb", "rbbb".
std::string pathology_name(PathologyType t);

/// One entry of "pathologies" as given (geometry-free).
struct EpScenePathology {
  std::string path;            ///< "pathologies[i]"
  PathologyType type = PathologyType::scar;
  std::vector<int> labels;     ///< scar/ablation by per-tet label (has_labels)
  bool has_labels = false;
  Vec3 center_mm = Vec3::Zero();  ///< scar/ablation (without labels), ectopic
  double radius_mm = 5;        ///< mm (scar/ablation 5, ectopic 4)
  double conductivity_factor = 0;  ///< scar (ablation: 0)
  double onset_ms = 0, duration_ms = 4, amplitude = 1;  ///< ectopic
};

/// The EP scene, validated, with every default filled in (see the key list above).
struct EpScene {
  std::string source;          ///< the scene file (for messages)
  nlohmann::json json;         ///< the scene as given (written into outputs' metadata)
  EpModelKind ep_model = EpModelKind::aliev_panfilov;
  EpScheme scheme = EpScheme::strang;
  double dt_ms = 0.5;
  double duration_ms = 500;
  double apd_ms = 300;                      ///< used when ms_per_unit is absent
  std::optional<double> ms_per_unit;        ///< ms per model time unit, if given
  double cv_mm_per_ms = 0.6;
  double cv_across_mm_per_ms = 0.3;         ///< default cv sqrt(r)
  double r = 0.25;
  bool calibrate = true;
  CalibrationMesh calibration_mesh = CalibrationMesh::kuhn_cable;
  std::optional<double> d0_mm2_per_unit;    ///< explicit d0 (mm^2 per model time unit)
  EpLinearSolver linear_solver = EpLinearSolver::cg;
  bool default_sites = true;
  std::optional<double> eikonal_curvature_mm2_per_ms;  ///< mm^2/ms; absent: 0 (the plain eikonal)
  std::vector<EpSceneStimulus> stimuli;
  std::vector<EpScenePathology> pathologies;
  double save_interval_ms = 5;              ///< outputs.save_interval_ms (ms; 0: maps only)
};

/// Validates the EP keys of `scene` (a JSON object) and fills the defaults. Top-level keys
/// must be EP keys (ep_scene_keys) or in `other_keys` (keys other modules parse, e.g. lib/mechanics'
/// "mechanics" and "cycle"). InputError(source, key path, ...) for a wrong type, range or
/// combination anywhere.
EpScene parse_ep_scene(const nlohmann::json& scene, const std::string& source,
                       const std::set<std::string>& other_keys = {});

/// ms per model time unit: scene.ms_per_unit, else from scene.apd_ms on the 0D model.
double ep_ms_per_unit(const EpScene& scene, const AlievPanfilovParams& model = {});

/// The stimuli and conductivity scales a scene builds on a mesh.
struct EpStimuli {
  /// Default sites (minus those a bundle branch block removes), then the scene's stimuli, then
  /// ectopic foci: this order.
  std::vector<Stimulus> stimuli;
  std::vector<double> tet_scale;    ///< #M conductivity multipliers, or empty (no scar/ablation)
  std::vector<std::string> built;   ///< pathologies (in scene order), sites, stimuli
};

/// Resolves the scene's pathologies, default sites and stimuli against the model geometry:
/// `mesh`, its named `surfaces` (lv_endo/rv_endo for the default sites), per-tet `labels`
/// (empty if the model has none). `model_source` names the model in errors. InputError if a
/// selection is empty, a node is outside the mesh, labels are needed and absent, a default-site
/// surface is missing, or no stimulus is left.
EpStimuli resolve_ep_stimuli(const EpScene& scene, const TetMesh& mesh,
                             const std::map<std::string, Triangles>& surfaces,
                             const std::vector<int>& labels, const std::string& model_source);

/// Everything a scene builds on a model, ready to run.
struct EpSetup {
  EpModelKind ep_model = EpModelKind::aliev_panfilov;
  double ms_per_unit = 0;
  double cv_mm_per_ms = 0, cv_across_mm_per_ms = 0;  ///< targets
  double r = 0;                    ///< conductivity ratio: the scene's (eikonal), the one used (aliev-panfilov)
  EpStimuli stimuli;               ///< .built ends with the conductivity choice (aliev-panfilov)
  /// aliev-panfilov: model, units, scheme, dt, solver, conductivity (d0 given, calibrated or
  /// from the continuum front speed; r; fibres; tet_scale).
  MonodomainParams monodomain;
  EpRunSettings run;               ///< aliev-panfilov: duration, stimuli, save interval, progress
  EikonalParams eikonal;           ///< eikonal: velocities, fibres, tet_scale, sources
  std::optional<CvCalibrationResult> calibration;
  double calibration_h_mm = 0;     ///< mean edge the calibration used (mm)
};

/// parse -> build: resolves the stimuli and builds the parameters of the scene's model
/// (calibrating the conductivity on a slab or cables of the mesh's mean edge when the scene asks;
/// that runs front simulations). `fibres`: #M unit fibres (required unless ep_model is none).
/// ep_model none: an EpSetup with nothing built.
EpSetup build_ep_setup(const EpScene& scene, const TetMesh& mesh,
                       const std::map<std::string, Triangles>& surfaces, const std::vector<int>& labels,
                       const Points& fibres, const std::string& model_source);

/// The setup's part of a run summary: ep_model, built, ms_per_unit, cv_target_mm_per_ms,
/// cv_across_target_mm_per_ms, r; eikonal also eikonal_curvature_mm2_per_ms; aliev-panfilov also d0_mm2_per_unit, d0_mm2_per_ms, scheme,
/// dt_ms and calibration {mesh, h_mm, mesh_tets, mesh_mean_edge_mm, d0, r, d0_analytic, cv_along,
/// cv_across, runs, wall_ms} when calibrated.
nlohmann::json ep_setup_summary(const EpSetup& setup);

/// V in mV of a frame of u (model units): units.rest_mV + units.amplitude_mV u.
Eigen::VectorXd u_to_mV(const Eigen::VectorXd& u, const ApUnits& units);
/// A frame of u (EpResult::frames_u) as a vector.
Eigen::VectorXd frame_vector(const std::vector<float>& u);

/// Activation statistics of an activation map (ms, -1 = not activated).
struct ActivationStats {
  long activated = 0;          ///< nodes with a time >= 0
  long nodes = 0;              ///< all nodes
  double first_ms = 0, last_ms = 0;  ///< earliest and latest activation (0 if none)
  double total_ms = 0;         ///< total activation time last - first (0 if none)
};
ActivationStats activation_stats(std::span<const double> activation_ms);

}  // namespace proheart
