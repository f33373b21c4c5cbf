#pragma once
// Cardiac function of a moving heart model (Sermesant's thesis, section 4.2): cavity volumes and
// ejection fraction, the LV long axis, rotation / twist / torsion, radial contraction, wall
// thickness per AHA segment and Green-Lagrange strain (radial, circumferential, longitudinal).
// Works on any sequence of displacements of a heart model's nodes: from a simulation, a
// segmentation or the analytic phantom.
//
// Conventions (also written into the JSON by to_json):
// - Reference configuration: the end-diastolic (ED) frame, the frame of the largest LV volume.
//   Every relative measure (rotation, radial contraction, thickening, strain) is relative to ED.
// - Long axis: from the volume inertia of the closed LV cavity at ED (lv_long_axis), fixed for
//   the whole sequence, oriented base -> apex; levels are thirds of the base-apex length by default.
// - Rotation: degrees, counter-clockwise seen from the apex is positive (right-handed about the
//   base -> apex direction, which points toward an observer at the apex).
//   Twist = mean apical rotation - mean basal rotation (degrees); torsion = twist / base-apex
//   length (deg/mm; x10 for deg/cm).
// - Radial contraction: 100 (r_ED - r) / r_ED (%), r the distance to the axis: positive when a
//   point moves toward the axis.
// - Strain: E = (F^T F - I)/2 of each tet from ED, projected on the radial, circumferential
//   (axis x radial, the positive-rotation direction) and longitudinal (base -> apex) directions at
//   the tet centroid at ED; averages are weighted by ED tet volume.

#include <array>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/ejection.h"
#include "analysis/long_axis.h"
#include "core/types.h"
#include "tetmesh/tet_mesh.h"

namespace proheart {

/// The input: a heart model's geometry and its motion. (lib/analysis cannot see lib/io's
/// HeartModel; a tool copies the parts it needs.)
struct HeartMotion {
  TetMesh mesh;                              ///< reference points (#N by 3, mm) and tets (#M by 4)
  std::vector<int> aha;                      ///< per tet: AHA segment 1..17, 0 = none; empty if absent
  std::map<std::string, Triangles> surfaces; ///< "lv_endo" (required), "rv_endo", "epi" (optional), oriented out of the myocardium
  std::vector<double> times_ms;              ///< frame times (ms), strictly increasing, >= 2 frames
  std::vector<Points> displacements;         ///< per frame: #N by 3 displacement (mm) from mesh.points
  std::string model_file = "model";          ///< names used in error messages
  std::string series_file = "series";
};

struct MotionAnalysisParams {
  /// Level boundaries on the normalised axial coordinate (0 base, 1 apex): base < [0],
  /// equator < [1], apex beyond. Must satisfy 0 < [0] < [1] < 1.
  std::array<double, 2> level_bounds{1.0 / 3.0, 2.0 / 3.0};
  /// Points (and tet centroids) closer to the axis at ED than this fraction of the base-apex
  /// length are left out of rotation, radial contraction and radial/circumferential strain
  /// (their angle is ill-defined).
  double min_radius_fraction = 0.05;
  /// Surface whose basal and apical rotations give the headline twist (the seed's fig. 9 uses
  /// the epicardium); "lv_endo" is used if it is absent.
  std::string twist_surface = "epi";
  /// Surface whose radial contraction is the headline one (the seed's fig. 10: the endocardium).
  std::string radial_surface = "lv_endo";
  bool thickness = true;  ///< compute wall thickness
  bool strain = true;     ///< compute strain (needs tets)
};

/// A peak (largest absolute value) of a curve.
struct Peak {
  double value = 0;           ///< signed value at the peak
  int frame = -1;
  double time_ms = 0;
  double time_to_peak_ms = 0; ///< time_ms - t_ED (negative if the peak precedes ED)
};

/// Per-level curves of one point set (a surface, or the LV myocardium).
struct LevelCurves {
  std::string name;                               ///< "lv_endo", "rv_endo", "epi", "myocardium"
  std::array<int, 3> point_count{0, 0, 0};        ///< points used per level (base, equator, apex)
  /// Per level: mean ED distance (mm) of its points from the base point along the axis (base ->
  /// apex); a measure linear in the axial coordinate averages to its value there.
  std::array<double, 3> mean_axial_mm{0, 0, 0};
  std::array<std::vector<double>, 3> rotation_deg;///< per level, per frame: mean rotation (deg)
  std::array<std::vector<double>, 3> radial_pct;  ///< per level, per frame: mean radial contraction (%)
  std::vector<double> twist_deg;                  ///< per frame: apex - base rotation (deg)
  std::vector<double> torsion_deg_per_mm;         ///< per frame: twist / base-apex length
  Peak peak_twist;
};

/// One curve of a group (an AHA segment, a level, or "global").
struct GroupCurve {
  std::string group;            ///< "1".."17", "base"/"equator"/"apex", or "global"
  int count = 0;                ///< vertices or tets in the group
  std::vector<double> values;   ///< per frame
  Peak peak;                    ///< of values (strain) or of values - values[ED] (thickness)
};

struct MotionAnalysis {
  std::vector<double> times_ms;
  int ed_frame = -1, es_frame = -1;          ///< from the LV volume curve
  std::vector<double> lv_volume_mm3;         ///< per frame
  std::vector<double> rv_volume_mm3;         ///< per frame; empty without "rv_endo"
  EjectionSummary lv;
  EjectionSummary rv;                        ///< valid if !rv_volume_mm3.empty() (its own ED/ES)
  LongAxis axis;                             ///< at ED
  std::array<double, 2> level_bounds{};
  std::vector<LevelCurves> levels;           ///< one per point set
  std::string twist_surface;                 ///< which entry of `levels` gives the headline twist
  std::string radial_surface;
  bool thickness_by_aha = false;             ///< false: per level (no AHA labels)
  std::vector<GroupCurve> thickness_mm;      ///< per AHA segment (or level), mean endo->epi distance
  std::array<std::vector<GroupCurve>, 3> strain; ///< [radial, circumferential, longitudinal]: "global" first, then AHA segments
  std::vector<std::string> notes;            ///< what was left out and why

  const LevelCurves* level_curves(const std::string& name) const {
    for (const auto& l : levels)
      if (l.name == name) return &l;
    return nullptr;
  }
};

/// Analyses the motion. Throws InputError (naming model_file / series_file and the field) if
/// there are fewer than 2 frames, times do not increase, a displacement's row count differs
/// from the model's node count or holds non-finite values, "lv_endo" is missing or not open at
/// the base, a surface indexes a missing node, the LV cavity has non-positive volume (wrongly
/// oriented endocardium), or the parameters are impossible.
MotionAnalysis analyse_motion(const HeartMotion& motion, const MotionAnalysisParams& params = {});

/// The extreme of a curve in one direction: `direction` +1 its maximum, -1 its minimum, of
/// values - offset (non-finite values skipped); time_to_peak_ms from `ed_frame` as in Peak.
/// frame -1 (value NaN) if no value is finite.
Peak directed_peak(const std::vector<double>& values, const std::vector<double>& times_ms, int ed_frame,
                   int direction, double offset = 0);

/// What the AHA bull's-eye plots show, per segment s = 1..17 at index s - 1; NaN where the model
/// has no tets (strain) or outer-wall vertices (thickness) of that segment, or the quantity was
/// not computed (no AHA labels, --no-strain, --no-thickness).
/// - Peak strain: the extreme of the segment's mean Green-Lagrange strain curve (relative to
///   ED) in the physiological direction: the MAXIMUM for radial (wall thickening), the MINIMUM for
///   circumferential and longitudinal (shortening). Dimensionless (x 100 for %). A segment that
///   never moves that way gets its value closest to it (at worst 0, at ED).
/// - Thickening: 100 (max_t h(t) - h(ED)) / h(ED) (%), h the segment's mean wall thickness.
/// - Times to peak: ms from the FIRST frame of the series (t_peak - t_0; the stimulus or R-wave
///   reference of a beat that starts there), for each quantity.
struct AhaSegmentPeaks {
  static constexpr int kSegments = 17;
  using PerSegment = std::array<double, kSegments>;
  std::array<PerSegment, 3> strain;           ///< [radial, circumferential, longitudinal], peak values
  std::array<PerSegment, 3> strain_time_ms;   ///< time to peak of each, from the first frame
  PerSegment thickness_ed_mm;                 ///< h(ED)
  PerSegment thickening_percent;
  PerSegment thickening_time_ms;              ///< time of max h, from the first frame
  bool any() const;                           ///< any finite value
};

/// Per-segment peaks of an analysis (see AhaSegmentPeaks); all NaN without AHA labels.
AhaSegmentPeaks aha_segment_peaks(const MotionAnalysis& a);

/// "basal anterior", ..., "apical lateral", "apex" for s = 1..17 (Cerqueira et al. 2002).
const std::string& aha_segment_name(int s);

/// All measures with their units and the conventions, as JSON (keys carry the unit: "_mm3",
/// "_ml", "_deg", "_percent", "_ms"...).
nlohmann::json to_json(const MotionAnalysis& a);

}  // namespace proheart
