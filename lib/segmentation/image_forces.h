#pragma once
// The external energy of the deformable model (Sermesant's thesis, section 6.1): image forces
// on the surface nodes of a heart model, toward the nearest image boundary along each node's
// normal, and their time-continuous interpolation between the frames of a 4D sequence (6.1.1).
//
// Per frame, once (prepare_frame): the image smoothed by a Gaussian of sigma mm and its
// gradient, both in world units (intensity, intensity/mm).
//
// Per surface node p with unit normal n (outward of the myocardium: into the blood on the
// endocardium, out of the heart on the epicardium), search_along_normal samples the line
// p + s n, s in [-R, R] mm, every step_mm, and keeps the candidates s where
//   - D(s) = polarity * grad I . n is a local maximum and over the gradient threshold,
//   - the gradient direction agrees: D(s) >= min_cosine |grad I|,
//   - the region test holds: I(s - probe n) lies in the wall's range, I(s + probe n) in the
//     outside's: each between the level half-way between the two region intensities and one
//     contrast |outside - wall| beyond its own region's intensity (so the blood behind a thin
//     wall does not pass for the wall).
// polarity is the expected sign of dI/dn: +1 where the outside is brighter than the muscle
// (cine MRI endocardium: blood brighter), -1 where it is darker (epicardium: background). By
// default it comes from the region intensities estimated on the first frame from the initial
// model: per region, the medians probe_mm inside its surface (the wall) and outside_probe_mm
// beyond it, so a modality with dark blood (SPECT) needs no setting, and a region with too little
// contrast for the noise (min_contrast_to_noise) gets no force.
// A gradient peak's offset is refined to where the intensity crosses half-way between its
// values one probe before and after (exact for a blurred step); the nearest peak wins (the
// seed: "the closest image boundary"). When no peak passes, the fallback is the nearest crossing,
// from the myocardium's side to the outside's, of the level half-way between the two region
// intensities where the gradient passes the same tests: the outer boundary of a wall thinner
// than the blur (the RV free wall under thick slices), whose edge merges with the endocardium's
// into one gradient peak.
//
// The force on node i is a spring toward its target y_i: f_i = k_i c_i (y_i - x_i), with
// k_i = weight_region * stiffness_kPa_per_mm * A_i (A_i the node's third of the area of its
// region's triangles at rest, mm^2; k_i in mN/mm), c_i in [0, 1] the confidence of the target
// (1 found, 0 none; after smoothing over the neighbours, their weighted mean). Targets farther
// than max_distance_mm are rejected. The spring is meant to be treated implicitly: a stepper
// whose spring_stiffness is k (springs to the rest positions X) plus the external load
//   F_i = k_i (c_i (y_i - X_i) + (1 - c_i) U_i)
// gives the force k_i c_i (y_i - x_i) with the stiff part in the factored matrix, so a stiff
// image force does not limit the step (ImageForceField::load).
//
// Time-continuous force field: at time t in [t_a, t_b] (consecutive frames) the force is
// (1 - w) f_a + w f_b, w = (t - t_a) / (t_b - t_a), f_a and f_b computed on frames a and b from
// the same current positions; the integrator's step is independent of the frame rate.
//
// Search range shrinking: the k-th evaluation uses R_k = R_min + (R - R_min) exp(-k / tau)
// (R the region's search_range_mm, R_min = min_search_range_mm, tau = shrink_evaluations):
// the wide first searches bring the model onto the boundaries, the later narrow ones keep it
// from jumping to a neighbouring edge.
//
// Units: mm, ms, intensities as in the image; forces mN, stiffness mN/mm.

#include <array>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "image/filters.h"
#include "image/image3.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// The surfaces that can carry image forces, in the order a node shared by two is assigned.
inline const std::array<std::string, 4> kForceRegions{"lv_endo", "rv_endo", "epi", "base"};

struct RegionForceParams {
  bool enabled = true;
  double weight = 1.0;          ///< multiplier of the stiffness (>= 0)
  double search_range_mm = 10;  ///< R: the search covers s in [-R, R] along the normal (> 0)
  /// Expected sign of dI/dn along the outward normal: +1, -1, or 0 = from the region
  /// intensities of the first frame (sign of outside - myocardium).
  int polarity = 0;
};

struct ImageForceParams {
  /// Per region (keys of kForceRegions). Defaults: lv_endo, rv_endo, epi enabled; base
  /// disabled (the basal cut is rarely an image edge: the atria go on above it).
  std::map<std::string, RegionForceParams> regions = default_regions();
  double smoothing_sigma_mm = 1.5;      ///< Gaussian smoothing of each frame (mm, >= 0)
  /// Spring per unit surface area (kPa/mm = mN/mm^3, > 0). On the phantom (scripts/bench/
  /// results/segment.md) 20 and 50 give the same ES volume; 200 inverts tets under noisy targets.
  double stiffness_kPa_per_mm = 20.0;
  double sample_step_mm = 0.5;          ///< sampling step along the normal (mm, > 0)
  /// Gradient threshold as a fraction of the ideal edge's peak gradient, contrast /
  /// (sqrt(2 pi) sigma), contrast = |outside - myocardium| of the region (in (0, 1)).
  double gradient_fraction = 0.15;
  double min_cosine = 0.5;              ///< gradient direction test: D >= min_cosine |grad I|
  double probe_mm = 2.0;                ///< region test probes at s -/+ probe_mm (mm, > 0)
  double outside_probe_mm = 3.0;        ///< where the outside intensity is estimated (mm, > 0)
  double max_distance_mm = 8.0;         ///< targets farther than this are rejected (mm, > 0)
  int smoothing_iterations = 2;         ///< passes of neighbour averaging of the forces (>= 0)
  double min_search_range_mm = 5.0;     ///< R_min of the shrinking range (mm, > 0)
  double shrink_evaluations = 20;       ///< tau of the shrinking range (evaluations, > 0)
  /// A region whose contrast |outside - myocardium| on the first frame is below this many
  /// robust sigmas of its samples (1.4826 MAD, the mean of the wall's and the outside's) gets no
  /// force (an all-noise image, a region the modality does not show), with a warning (>= 0).
  /// The sigmas hold the tissue's own structure as well as the noise: on a real bSSFP cine the
  /// blood pool's trabeculae, papillary muscles and the partial volume of 8 mm slices give the
  /// LV endocardium 1.65 (Sunnybrook SCD0000301: outside 134.6, wall 62.3, mean of the two sigmas 43.8), while
  /// what must get no force sits far below 1: pure noise ~0.1, the SPECT phantom's faint RV 0.03
  /// and epicardium 0.50. (2, the first value, silenced the real case's endocardium.)
  double min_contrast_to_noise = 1.0;
  /// The targets are searched again when the load is asked this long (ms, >= 0) after the last
  /// search; in between the springs pull toward the last targets. 0: a search at every call.
  double update_interval_ms = 0.0;

  static std::map<std::string, RegionForceParams> default_regions();
};

/// Reads the per-region parameters and the global ones from JSON (the --params file of
/// segment-sequence): {"stiffness_kPa_per_mm": 5, "regions": {"rv_endo": {"enabled": false}}}.
/// Missing keys keep their value in `p`; an unknown key, a wrong type or an impossible value is
/// an InputError naming `source` and the key path.
void image_force_params_from_json(const nlohmann::json& j, ImageForceParams& p, const std::string& source);
nlohmann::json image_force_params_to_json(const ImageForceParams& p);
/// InputError (naming `source` and the field) unless the parameters are usable.
void validate_image_force_params(const ImageForceParams& p, const std::string& source);

/// One frame ready for the search: smoothed image and its world gradient.
struct PreparedFrame {
  Image3<float> smooth;   ///< intensities (image units)
  Gradient3<float> grad;  ///< intensity per mm, world axes
  double time_ms = 0;
  Mat3 to_index = Mat3::Identity();  ///< world -> index linear part
  Vec3 to_index_offset = Vec3::Zero();
};

/// Smooths `image` (sigma mm) and takes its gradient. InputError (field "frame", naming
/// `source`) if the image has NaN or infinite voxels.
PreparedFrame prepare_frame(const Image3<float>& image, double sigma_mm, double time_ms,
                            const std::string& source = "image");

/// Trilinear samples of a prepared frame at world point x (mm); false outside the grid.
bool sample_intensity(const PreparedFrame& f, const Vec3& x, float& value);
bool sample_gradient(const PreparedFrame& f, const Vec3& x, Vec3& g);

/// What the search needs to know of a region.
struct BoundaryCriteria {
  int polarity = 1;                ///< expected sign of dI/dn (+1 or -1)
  double gradient_threshold = 0;   ///< intensity/mm
  double min_cosine = 0.5;
  double inside_intensity = 0;     ///< the wall just inside the region (median)
  double outside_intensity = 0;    ///< beyond the surface (median)
  double probe_mm = 2.0;
  double step_mm = 0.5;
  bool usable = true;              ///< false: the region's contrast is too weak, no search
};

struct BoundaryHit {
  bool found = false;
  double offset_mm = 0;   ///< s: the target is p + s n
  double strength = 0;    ///< polarity * dI/dn at the target (intensity/mm)
};

/// The nearest boundary point on p + s n, |s| <= range_mm (see the file comment).
BoundaryHit search_along_normal(const PreparedFrame& frame, const Vec3& p, const Vec3& n, double range_mm,
                                const BoundaryCriteria& criteria);

/// Linear interpolation in time: the frames a <= b around t and the weight w of b
/// ((1 - w) f_a + w f_b). t before the first frame or after the last is clamped (a = b).
struct FrameBracket {
  std::size_t a = 0, b = 0;
  double w = 0;
};
FrameBracket bracket_frames(const std::vector<double>& times_ms, double t_ms);

/// The median intensities of the regions and of the myocardium, on one frame.
struct RegionIntensities {
  double myocardium = 0;       ///< median over the tets' centroids (for the summary)
  std::map<std::string, double> inside;   ///< per region: median at probe_mm inside (the wall)
  std::map<std::string, double> outside;  ///< per region: median at outside_probe_mm along the normal
  std::map<std::string, int> polarity;    ///< the polarity used per region
  std::map<std::string, double> gradient_threshold;  ///< intensity/mm
  std::map<std::string, double> contrast_to_noise;   ///< |outside - myocardium| / robust sigma
};

/// The surface nodes carrying image forces: which region, area, neighbours.
struct ForceSurface {
  std::vector<int> nodes;          ///< mesh node of each surface node
  std::vector<int> region;         ///< index into kForceRegions
  std::vector<double> area_mm2;    ///< the node's third of its region's triangle areas at rest
  std::vector<std::vector<int>> neighbours;  ///< surface-node indices, same region
  std::array<Triangles, kForceRegions.size()> triangles;  ///< each region's triangles (mesh ids)
};

/// Builds the force surface from the model's named surfaces (only the enabled regions).
/// InputError (naming `source`) if no enabled region is present in `surfaces`.
ForceSurface build_force_surface(const TetMesh& mesh, const std::map<std::string, Triangles>& surfaces,
                                 const ImageForceParams& p, const std::string& source);

/// Unit area-weighted normals (#surface nodes by 3) of the surface nodes at positions P,
/// computed per region from its triangles (outward of the myocardium).
Points surface_normals(const ForceSurface& s, const Points& P);

/// Per-node targets on one frame: displacement to the target (mm) and confidence in [0, 1].
struct FrameTargets {
  Points to_target;           ///< #surface nodes by 3: y_i - x_i (0 where none)
  std::vector<double> confidence;
  long found = 0;             ///< nodes with a target before smoothing
};

/// The time-continuous image force field of a sequence on a model.
/// What an ImageForceField carries from one load() to the next (a checkpoint): the search
/// count (the shrinking range), the time of the last search and the targets it found.
struct ImageForceState {
  long evaluations = 0;
  double last_confidence = 0, last_search_ms = 0;
  Points pull;                     ///< per surface node (mm)
  std::vector<double> confidence;  ///< per surface node
};

class ImageForceField {
 public:
  /// Prepares every frame (smoothing, gradient) and estimates the region intensities on frame
  /// 0 at the mesh's rest positions. `frames` and `times_ms` as in Sequence4. Throws InputError
  /// (naming `source`) for a bad parameter, frames of different grids, NaN voxels, a model
  /// outside the image.
  ImageForceField(const TetMesh& mesh, const std::map<std::string, Triangles>& surfaces,
                  const std::vector<Image3<float>>& frames, const std::vector<double>& times_ms,
                  const ImageForceParams& params, const std::string& source = "sequence");

  /// #N per-node spring stiffness (mN/mm) of the image springs (0 off the surface): give it to
  /// the stepper (DynamicsParams::spring_stiffness) so the springs are implicit.
  const Eigen::VectorXd& spring_stiffness() const { return stiffness_; }

  /// Targets on frame `f` from positions P (#N by 3), search ranges scaled by range_scale.
  FrameTargets targets(std::size_t f, const Points& P, double range_mm_scale = 1.0) const;

  /// The external load (3N interleaved, mN) at time t for the current displacement U (3N, mm)
  /// of a stepper whose springs are spring_stiffness(): F_i = k_i (c_i (y_i - X_i) + (1 - c_i) U_i)
  /// with c and y blended between the two frames around t. A search advances the shrink counter.
  Eigen::VectorXd load(double t_ms, const Eigen::VectorXd& U);

  /// Mean confidence of the last load() (the fraction of the surface that sees a boundary):
  /// low values say that the image forces are weak.
  double last_mean_confidence() const { return last_confidence_; }
  const RegionIntensities& intensities() const { return intensities_; }
  const ForceSurface& surface() const { return surf_; }
  const std::vector<double>& times_ms() const { return times_; }
  std::size_t frame_count() const { return frames_.size(); }
  long evaluations() const { return evaluations_; }
  /// The state to checkpoint, and its restore (the same mesh, frames and parameters).
  ImageForceState state() const { return {evaluations_, last_confidence_, last_search_ms_, pull_, confidence_}; }
  void restore(const ImageForceState& s);
  /// Summary for a report: regions, node counts, intensities, polarity, thresholds.
  nlohmann::json describe() const;

 private:
  double current_range_scale() const;

  const TetMesh* mesh_;
  ImageForceParams p_;
  std::string source_;
  std::vector<PreparedFrame> frames_;
  std::vector<double> times_;
  ForceSurface surf_;
  RegionIntensities intensities_;
  std::array<BoundaryCriteria, kForceRegions.size()> criteria_;
  Eigen::VectorXd stiffness_;
  long evaluations_ = 0;
  double last_confidence_ = 0;
  double last_search_ms_ = 0;
  Points pull_;                     ///< per surface node: c_a (y_a - X) + c_b (y_b - X) (mm)
  std::vector<double> confidence_;  ///< per surface node: c_a + c_b
};

}  // namespace proheart
