#pragma once
// The seed's simplified Aliev-Panfilov model (Sermesant's thesis, eq. 1), in model units:
//
//   du/dt = div(D grad u) + k u (1 - u)(u - a) - u z
//   dz/dt = -eps (k u (u - a - 1) + z)
//
// with u the normalised action potential (0 rest, ~1 plateau), z the recovery variable, and the
// constant eps = 0.01, k = 8, a = 0.15 of the seed. Time t is dimensionless ("model units");
// lengths are mm, so d0 is in mm^2 per model time unit.
//
// Unit conversion at the edge (DESIGN.md, Units):
//   t_ms = ms_per_unit * t,    V_mV = rest_mV + amplitude_mV * u   (default -80 + 100 u).
// The often-quoted 12.9 ms per unit belongs to the FULL Aliev-Panfilov model (its eps depends
// on u and z). With the seed's constant eps = 0.01 the 0D action potential lasts about 125 model
// units (APD50 ~ 124.8, measured by apd50_model_units), which would be 1.6 s at 12.9 ms/unit.
// So proheart chooses the time scale from a target APD: ms_per_unit = APD_target / APD50_model
// (300 ms -> ~2.40 ms/unit), and the conductivity from a target conduction velocity with the
// bistable front speed c = sqrt(k d0 / 2) (1 - 2a) mm/unit (= 1.4 sqrt(d0) for k=8, a=0.15):
// d0 = 2 (c_target * ms_per_unit / (1 - 2a))^2 / k for c_target in mm/ms.

#include <vector>

namespace proheart {

struct AlievPanfilovParams {
  double k = 8.0;       ///< reaction strength (per model time unit)
  double a = 0.15;      ///< excitation threshold (dimensionless)
  double eps = 0.01;    ///< recovery rate (per model time unit), constant in the seed
  double threshold = 0.5;  ///< u level whose upward (downward) crossing defines activation
                           ///< (repolarisation); 0.5 of the 0-1 amplitude gives APD50
};

/// Physical scales of the dimensionless model.
struct ApUnits {
  double ms_per_unit = 2.4;    ///< ms per model time unit (chosen from a target APD)
  double rest_mV = -80.0;      ///< V at u = 0 (mV)
  double amplitude_mV = 100.0; ///< V(u=1) - V(u=0) (mV)
  double to_mV(double u) const { return rest_mV + amplitude_mV * u; }
};

/// Reaction terms of the model at (u, z): du/dt (without diffusion) and dz/dt.
inline double ap_du(const AlievPanfilovParams& p, double u, double z) {
  return p.k * u * (1.0 - u) * (u - p.a) - u * z;
}
inline double ap_dz(const AlievPanfilovParams& p, double u, double z) {
  return -p.eps * (p.k * u * (u - p.a - 1.0) + z);
}

/// Upper bound of |d(du/dt)/du| over u in [0, 1] and z on its range [0, k (1+a)^2 / 4]: the
/// reaction's stiffness (per model time unit), part of the explicit stability bound.
double reaction_stiffness_bound(const AlievPanfilovParams& p);

/// 0D action potential from u(0) = `u0` (> a), z(0) = 0, integrated by RK4 with step `dt`
/// (model units): the time between the upward and the downward crossing of p.threshold
/// (model units). Throws InputError if the cell does not fire or does not repolarise.
double apd50_model_units(const AlievPanfilovParams& p, double u0 = 0.3, double dt = 1e-3);

/// ms per model unit that makes the 0D APD50 equal `target_apd_ms` (ms, > 0).
double ms_per_unit_for_apd(const AlievPanfilovParams& p, double target_apd_ms);

/// Bistable (Nagumo) front speed sqrt(k d0 / 2)(1 - 2a) in mm per model unit for d0 in mm^2 per
/// model unit: the planar front speed of the model when z is negligible at the front.
double bistable_front_speed(const AlievPanfilovParams& p, double d0);

/// d0 (mm^2 per model unit) whose bistable front speed is `cv_mm_per_ms` at `ms_per_unit`.
double d0_for_front_speed(const AlievPanfilovParams& p, double cv_mm_per_ms, double ms_per_unit);

}  // namespace proheart
