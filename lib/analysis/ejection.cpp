#include "analysis/ejection.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace proheart {

EjectionSummary ejection_summary(const std::vector<double>& v) {
  PROHEART_REQUIRE(v.size() >= 2, "", "volume", "need at least 2 frames, got " << v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    PROHEART_REQUIRE(std::isfinite(v[i]) && v[i] > 0, "", "volume",
                     "frame " << i << ": cavity volume " << v[i] << " mm^3, expected > 0");
  EjectionSummary s;
  s.ed_frame = static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin());
  s.es_frame = static_cast<int>(std::min_element(v.begin(), v.end()) - v.begin());
  s.edv_mm3 = v[static_cast<std::size_t>(s.ed_frame)];
  s.esv_mm3 = v[static_cast<std::size_t>(s.es_frame)];
  s.sv_mm3 = s.edv_mm3 - s.esv_mm3;
  s.ef_percent = 100.0 * s.sv_mm3 / s.edv_mm3;
  return s;
}

}  // namespace proheart
