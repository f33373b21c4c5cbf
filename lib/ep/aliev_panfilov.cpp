#include "ep/aliev_panfilov.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace proheart {

double reaction_stiffness_bound(const AlievPanfilovParams& p) {
  // d/du [k u (1-u)(u-a)] = k (-3u^2 + 2(1+a)u - a): extremes at u = 0, 1 and the vertex.
  const auto fu = [&](double u) { return p.k * (-3 * u * u + 2 * (1 + p.a) * u - p.a); };
  const double uv = (1 + p.a) / 3.0;
  const double m = std::max({std::abs(fu(0)), std::abs(fu(1)), std::abs(fu(uv))});
  const double zmax = p.k * (1 + p.a) * (1 + p.a) / 4.0;
  return m + zmax;
}

double apd50_model_units(const AlievPanfilovParams& p, double u0, double dt) {
  PROHEART_REQUIRE(u0 > p.a && dt > 0, "aliev-panfilov", "u0", "needs u0 > a and dt > 0");
  double u = u0, z = 0, t = 0, up = -1;
  const double th = p.threshold;
  if (u >= th) up = 0;
  for (long step = 0; step < static_cast<long>(2000.0 / dt); ++step) {
    const double k1u = ap_du(p, u, z), k1z = ap_dz(p, u, z);
    const double k2u = ap_du(p, u + 0.5 * dt * k1u, z + 0.5 * dt * k1z),
                 k2z = ap_dz(p, u + 0.5 * dt * k1u, z + 0.5 * dt * k1z);
    const double k3u = ap_du(p, u + 0.5 * dt * k2u, z + 0.5 * dt * k2z),
                 k3z = ap_dz(p, u + 0.5 * dt * k2u, z + 0.5 * dt * k2z);
    const double k4u = ap_du(p, u + dt * k3u, z + dt * k3z), k4z = ap_dz(p, u + dt * k3u, z + dt * k3z);
    const double un = u + dt / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
    const double zn = z + dt / 6 * (k1z + 2 * k2z + 2 * k3z + k4z);
    if (up < 0 && u < th && un >= th) up = t + dt * (th - u) / (un - u);
    if (up >= 0 && u >= th && un < th) return t + dt * (u - th) / (u - un) - up;
    u = un;
    z = zn;
    t += dt;
  }
  throw InputError("aliev-panfilov", up < 0 ? "u0" : "eps",
                   up < 0 ? "the 0D cell does not fire" : "the 0D cell does not repolarise");
}

double ms_per_unit_for_apd(const AlievPanfilovParams& p, double target_apd_ms) {
  PROHEART_REQUIRE(std::isfinite(target_apd_ms) && target_apd_ms > 0, "aliev-panfilov",
                   "apd_ms", "target APD must be > 0 ms, got " << target_apd_ms);
  return target_apd_ms / apd50_model_units(p);
}

double bistable_front_speed(const AlievPanfilovParams& p, double d0) {
  return std::sqrt(p.k * d0 / 2.0) * (1.0 - 2.0 * p.a);
}

double d0_for_front_speed(const AlievPanfilovParams& p, double cv_mm_per_ms, double ms_per_unit) {
  PROHEART_REQUIRE(std::isfinite(cv_mm_per_ms) && cv_mm_per_ms > 0, "aliev-panfilov", "cv",
                   "conduction velocity must be > 0 mm/ms, got " << cv_mm_per_ms);
  PROHEART_REQUIRE(p.a < 0.5, "aliev-panfilov", "a", "a front needs a < 0.5, got " << p.a);
  const double c = cv_mm_per_ms * ms_per_unit / (1.0 - 2.0 * p.a);
  return 2.0 * c * c / p.k;
}

}  // namespace proheart
