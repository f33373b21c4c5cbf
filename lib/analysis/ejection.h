#pragma once
// End-diastole / end-systole and the ejection fraction from a cavity volume curve.

#include <vector>

namespace proheart {

struct EjectionSummary {
  int ed_frame = -1;       ///< frame of the largest volume (end-diastole)
  int es_frame = -1;       ///< frame of the smallest volume (end-systole)
  double edv_mm3 = 0;      ///< end-diastolic volume (mm^3)
  double esv_mm3 = 0;      ///< end-systolic volume (mm^3)
  double sv_mm3 = 0;       ///< stroke volume EDV - ESV (mm^3)
  double ef_percent = 0;   ///< ejection fraction 100 SV / EDV (%)
};

/// ED = the frame of the maximum volume, ES = the frame of the minimum (the first one on ties).
/// `volumes_mm3`: one cavity volume per frame (mm^3), at least 2 frames, all positive
/// (InputError otherwise, field "volume").
EjectionSummary ejection_summary(const std::vector<double>& volumes_mm3);

}  // namespace proheart
