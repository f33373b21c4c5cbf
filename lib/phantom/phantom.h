#pragma once
// An analytic moving biventricular heart: the known truth that meshing, anatomy, EP, analysis
// and segmentation are tested against.
//
// GEOMETRY (end-diastole, ED, t = 0), in the heart's LOCAL frame (mm): origin at the centre of
// the LV spheroids, +z along the long axis from apex to base, +x toward the RV (the septum is on
// the +x side of the LV), +y = z x x.
//   LV endocardium   q/a^2 + z^2/c^2 = 1,   q = x^2 + y^2   (prolate: c > a)
//   LV epicardium    q/A^2 + z^2/C^2 = 1,   A = a + lv_wall_mm, C = c + lv_apex_wall_mm
//                    (the two spheroids are concentric, NOT confocal: the wall is lv_wall_mm at
//                    the equator and lv_apex_wall_mm at the apex, slightly thinner in between)
//   RV endocardium   ((x-xr)/Ax)^2 + (y/Ay)^2 + ((z-zr)/Cr)^2 = 1 (an ellipsoid with its axes
//                    along the local axes, centre (xr, 0, zr), Ay > Ax so it wraps the septum)
//   RV epicardium    the same ellipsoid with each semi-axis + rv_wall_mm
//   base plane       z = h (everything with z > h is cut away)
// Labels of an ED point with z <= h, in this order: inside the LV endo spheroid -> LV blood;
// inside the LV epi spheroid -> myocardium; inside the RV endo ellipsoid -> RV blood; inside the
// RV epi ellipsoid -> myocardium; else background. So the RV cavity is a crescent whose inner
// (septal) wall is the LV epicardium, and the RV free wall is a shell of rv_wall_mm.
// The parameters are validated so that every ray from the long axis (fixed theta, z) meets the
// RV cavity in at most one interval that starts on the LV epicardium (no gap between LV and RV
// walls): all four boundaries are then graphs q = Q(theta, z) over the long axis.
//
// MOTION x = phi(X, t): a composition that is exactly invertible (cylindrical coordinates
// (q = r^2, theta, z) about the long axis of the ED point X):
//   f(t)      activation in [0, 1]: 0 at ED (t = 0), 1 at ES (t = es_fraction * period_ms);
//             half-cosine up in systole, half-cosine down in diastole, C1, periodic.
//   z' = G(z) = z_apex + integral_{z_apex}^{z} g(s) ds,  g(z) = 1 + f(t) e(z) > 0,
//             the epicardial apex z_apex = -C stays fixed; e(z) = +apex_cap_strain below the
//             endocardial apex (z <= -c: the apical cap thickens), a linear ramp over
//             strain_ramp_mm, then -long_strain up to the base (the base descends toward the
//             apex). G is piecewise quadratic, inverted in closed form.
//   theta' = theta - psi(z), psi(z) = f(t) (apex_rotation_deg + (base_rotation_deg -
//             apex_rotation_deg) (z - z_apex) / (h - z_apex)) in degrees, POSITIVE =
//             COUNTER-CLOCKWISE SEEN FROM THE APEX (= right-handed about the base->apex
//             direction, -z), linear in the ED axial coordinate.
//   q' = F(q; theta, z) piecewise linear and increasing in q, with break points at the LV endo
//             (Q_en(z)) and at the RV cavity interval [Q_in, Q_out](theta, z) of the ray:
//             slope s^2 = (1 - lv_ef f)/g inside the LV cavity, (1 - rv_ef f)/g inside the RV
//             cavity, 1/g everywhere else.
// The Jacobian determinant is det = g(z) dF/dq: exactly 1 everywhere outside the cavities (the
// myocardium, LV and RV, conserves its volume EXACTLY, pointwise), and exactly (1 - ef f(t)) in
// each cavity. Hence V_LV(t) = (1 - lv_ef f(t)) V_LV(0) and V_RV(t) = (1 - rv_ef f(t)) V_RV(0):
// the EFs are exactly lv_ef and rv_ef. V_LV(0) is the closed form of the truncated spheroid;
// V_RV(0) is an adaptive 2D quadrature over (z, theta) of the ray intervals (relative accuracy
// better than 1e-8, tested against a finer quadrature and a Monte-Carlo count).
// The ES LV endocardium is not an exact spheroid near the apex (g varies there); its volume is
// still exact. The map is continuous, piecewise smooth (kinks across the LV endocardium and the
// RV endocardium, where the slope in q changes).
//
// WORLD placement: x_world = center_mm + R x_local with R = [e_x e_y e_z], e_z = long_axis
// (apex -> base), e_x = rv_direction made orthogonal to e_z, e_y = e_z x e_x.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "core/types.h"

namespace proheart {

/// Labels of the phantom (label images, label_at).
inline constexpr std::int32_t kPhantomBackground = 0;
inline constexpr std::int32_t kPhantomMyocardium = 1;
inline constexpr std::int32_t kPhantomLVBlood = 2;
inline constexpr std::int32_t kPhantomRVBlood = 3;

/// Every parameter of the phantom. JSON keys are the member names; defaults give a human heart
/// (LV EDV 137 mL, RV EDV 145 mL, LV wall 10 mm, LV mass ~150 mL of myocardium, EF 60%).
struct PhantomParams {
  // --- geometry at ED (mm), local frame ---
  double lv_endo_radius_mm = 28;      ///< a: LV endo short semi-axis
  double lv_endo_half_length_mm = 55; ///< c: LV endo long semi-axis (> a)
  double lv_wall_mm = 10;             ///< A - a: LV wall at the equator
  double lv_apex_wall_mm = 10;        ///< C - c: LV wall at the apex
  double base_height_mm = 20;         ///< h: base plane z = h, in (-c, c)
  double rv_center_x_mm = 22;         ///< xr: RV ellipsoid centre, toward the RV (> 0)
  double rv_center_z_mm = 12;         ///< zr: RV ellipsoid centre along the long axis
  double rv_radius_x_mm = 36;         ///< Ax: RV endo semi-axis toward the RV
  double rv_radius_y_mm = 60;         ///< Ay: RV endo semi-axis across (wraps the septum)
  double rv_half_length_mm = 52;      ///< Cr: RV endo semi-axis along the long axis
  double rv_wall_mm = 4;              ///< RV free wall thickness (added to each semi-axis)
  // --- placement in the world (mm) ---
  std::array<double, 3> center_mm{0, 0, 0};      ///< world position of the LV spheroids' centre
  std::array<double, 3> long_axis{0, 0, 1};      ///< apex -> base direction (normalised)
  std::array<double, 3> rv_direction{1, 0, 0};   ///< toward the RV (orthogonalised to long_axis)
  // --- motion ---
  double period_ms = 1000;            ///< cycle length
  double es_fraction = 0.37;          ///< ES time / period, in (0.05, 0.95)
  double lv_ef = 0.60;                ///< LV ejection fraction, in [0, 0.9]
  double rv_ef = 0.55;                ///< RV ejection fraction, in [0, 0.9]
  double long_strain = 0.20;          ///< axial shortening of the wall above the ramp at ES, [0, 0.6]
  double apex_cap_strain = 0.15;      ///< axial thickening of the apical cap at ES, [0, 1]
  double strain_ramp_mm = 20;         ///< length of the ramp from cap strain to -long_strain (> 0)
  double apex_rotation_deg = 10;      ///< rotation at the epicardial apex at ES, CCW seen from apex
  double base_rotation_deg = -3;      ///< rotation at the base plane at ES (negative = clockwise)
  // --- variant ---
  /// An LV alone (as short-axis cine contours outline it): no RV cavity, no RV free wall; the
  /// myocardium is the LV wall, the epicardium the LV epi spheroid, rv volumes are 0 and the RV
  /// parameters are ignored (rv_direction still orients the local frame). The LV's motion is
  /// the biventricular phantom's, unchanged.
  bool lv_only = false;
};

/// Parses parameters from JSON: missing keys keep their defaults; an unknown key, a wrong type or
/// an impossible value is an InputError naming `source` (the file) and the key.
PhantomParams phantom_params_from_json(const nlohmann::json& j, const std::string& source = "");
/// Reads a parameter JSON file (InputError if unreadable or not JSON).
PhantomParams read_phantom_params(const std::filesystem::path& path);
/// All parameters as JSON (the keys phantom_params_from_json reads).
nlohmann::json phantom_params_to_json(const PhantomParams& p);
/// Throws InputError (naming `source` and the field) unless the parameters describe a valid
/// phantom (positive sizes, c > a, -c < h < c, RV reaching the base plane, no LV-RV gap, ...).
void validate_phantom_params(const PhantomParams& p, const std::string& source = "");

/// Where a ray from the long axis (local theta, z at ED) meets the anatomy: squared radii (mm^2).
struct RayIntervals {
  double q_lv_endo = 0;  ///< LV cavity is q in [0, q_lv_endo] (0 outside the endo's z-range)
  double q_lv_epi = 0;   ///< LV wall ends at q_lv_epi
  double q_rv_in = 0;    ///< RV cavity is q in [q_rv_in, q_rv_out] when rv_cavity
  double q_rv_out = 0;
  bool rv_cavity = false;
  double q_outer = 0;    ///< outer boundary of the myocardium along the ray (LV or RV epi)
};

/// The phantom: parameters plus derived constants. Cheap to copy; all queries are const and
/// thread-safe. Times t in ms (any real t, periodic), points in world mm.
class Phantom {
 public:
  /// Validates `params` (InputError naming `source`).
  explicit Phantom(const PhantomParams& params = {}, const std::string& source = "");

  const PhantomParams& params() const { return p_; }

  // --- frame and geometry ---
  Mat3 rotation() const { return R_; }  ///< columns e_x (to RV), e_y, e_z (apex -> base)
  Vec3 center() const { return c0_; }
  Vec3 to_local(const Vec3& world) const { return R_.transpose() * (world - c0_); }
  Vec3 to_world(const Vec3& local) const { return c0_ + R_ * local; }
  /// Unit long axis, apex -> base (world).
  Vec3 long_axis() const { return R_.col(2); }
  /// Unit direction from the LV axis toward the RV, perpendicular to the long axis (world).
  Vec3 rv_direction() const { return R_.col(0); }
  /// Epicardial apex (fixed in time), world mm.
  Vec3 apex_epi() const { return to_world(Vec3(0, 0, z_apex_)); }
  /// Endocardial apex at time t, world mm.
  Vec3 apex_endo(double t_ms) const;
  /// Centre of the base plane on the long axis at time t, world mm.
  Vec3 base_center(double t_ms) const;

  // --- time ---
  double period_ms() const { return p_.period_ms; }
  double es_time_ms() const { return p_.es_fraction * p_.period_ms; }
  /// Activation f(t) in [0, 1] (0 at ED, 1 at ES).
  double activation(double t_ms) const;

  // --- motion ---
  /// Forward map: world position at time t of the material point at world position X at ED.
  Vec3 forward(const Vec3& X_world, double t_ms) const;
  /// Inverse map: the ED (reference) world position of the material point at x at time t.
  Vec3 inverse(const Vec3& x_world, double t_ms) const;
  /// Deformation gradient dx/dX at (X, t) by central differences of forward() (step 1e-5 mm;
  /// the map is piecewise smooth, so at a kink this is a one-sided mix).
  Mat3 jacobian(const Vec3& X_world, double t_ms) const;
  /// Analytic det(dx/dX) = g(z) dF/dq (1 in the myocardium and outside, 1 - ef f(t) in a cavity).
  double jacobian_determinant(const Vec3& X_world, double t_ms) const;
  /// Rotation (degrees, CCW seen from the apex positive) at time t of the material level with
  /// ED local axial coordinate z_local_mm (apex level -C, equator 0, base h).
  double rotation_deg(double z_local_mm, double t_ms) const;
  double apex_level_mm() const { return z_apex_; }   ///< ED z of the apex level (-C)
  double equator_level_mm() const { return 0; }      ///< ED z of the equator level
  double base_level_mm() const { return p_.base_height_mm; }

  // --- labels ---
  /// Label of the material at world point x at time t (kPhantom*).
  std::int32_t label_at(const Vec3& x_world, double t_ms) const;
  /// Label of an ED point given in LOCAL coordinates; `rv_wall` is set for myocardium outside
  /// the LV epicardium (the RV free wall), if non-null.
  std::int32_t label_ed_local(const Vec3& X_local, bool* rv_wall = nullptr) const;
  /// The ray intervals at ED local (theta, z).
  RayIntervals ray(double theta, double z) const;

  // --- volumes (mL = 1000 mm^3) ---
  double lv_volume_ml(double t_ms) const { return (1 - p_.lv_ef * activation(t_ms)) * v_lv0_; }
  double rv_volume_ml(double t_ms) const { return (1 - p_.rv_ef * activation(t_ms)) * v_rv0_; }
  double lv_edv_ml() const { return v_lv0_; }
  double rv_edv_ml() const { return v_rv0_; }
  double lv_ef() const { return p_.lv_ef; }
  double rv_ef() const { return p_.lv_only ? 0.0 : p_.rv_ef; }
  /// Myocardial volume (LV + RV walls, constant in time: the motion conserves it exactly).
  double myocardium_volume_ml() const { return v_myo_; }
  /// Closed-form volume (mL) of the LV endo spheroid cut at the base plane at ED.
  static double truncated_spheroid_volume_ml(double a, double c, double h);

  // --- internals exposed for surfaces and tests ---
  double g_slope(double z, double f) const;     ///< g(z) = 1 + f e(z)
  double G(double z, double f) const;           ///< axial map
  double G_inverse(double zp, double f) const;  ///< its inverse
  /// q' = F(q) on a ray with intervals `r` at activation f and slope g.
  double F(double q, const RayIntervals& r, double f, double g) const;
  double F_inverse(double qp, const RayIntervals& r, double f, double g) const;
  double dF_dq(double q, const RayIntervals& r, double f, double g) const;
  /// Forward and inverse in LOCAL coordinates.
  Vec3 forward_local(const Vec3& X, double t_ms) const;
  Vec3 inverse_local(const Vec3& x, double t_ms) const;
  /// Half-angle of the RV cavity crescent at ED local z (theta in [-w, w]); 0 if none.
  double rv_half_angle(double z) const;
  /// Half-angle (theta in [-w, w]) where the RV epicardium stands outside the LV epicardium.
  double rv_epi_half_angle(double z) const;
  /// Lowest ED z of the RV cavity (bottom of the crescent).
  double rv_bottom_z() const { return z_rv_bottom_; }
  /// The ray (theta, z) against the whole RV endo / epi ellipsoid: the interval [q0, q1] of
  /// squared radii inside it (false if the ray misses it).
  bool ray_endo_raw(double theta, double z, double& q0, double& q1) const;
  bool ray_epi_raw(double theta, double z, double& q0, double& q1) const;

 private:
  // Ray from the axis at (cos theta, sin theta, z) against the ellipsoid with semi-axes (ax, ay, cz) centred
  // at (xr, 0, zr): the interval of rho^2 inside (false if none).
  bool ray_ellipsoid(double cs, double sn, double z, double ax, double ay, double cz, double& q0,
                     double& q1) const;
  // ray() from the direction's cosine and sine; q_outer only if with_outer.
  RayIntervals ray_cs(double cs, double sn, double z, bool with_outer) const;
  double rv_volume_quadrature(bool epi, double tol) const;

  PhantomParams p_;
  Mat3 R_;
  Vec3 c0_;
  double a_, c_, A_, C_, h_, z_apex_;
  double v_lv0_ = 0, v_rv0_ = 0, v_myo_ = 0;
  double z_rv_bottom_ = 0;

  // Derived constants only, no validation and no volumes (used by the validation itself).
  Phantom(const PhantomParams& params, const std::string& source, bool probe_only);
  friend double phantom_rv_volume_quadrature(const Phantom&, bool, double);
  friend void validate_phantom_params(const PhantomParams&, const std::string&);
};

/// V_RV(0) (epi = false) or the volume inside the RV epi ellipsoid, outside the LV epi and
/// below the base (epi = true), mL, by adaptive quadrature with relative tolerance `tol`.
double phantom_rv_volume_quadrature(const Phantom& ph, bool epi, double tol);

}  // namespace proheart
