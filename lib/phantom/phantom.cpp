// The analytic moving biventricular phantom: parameters, motion, labels, volumes.
// See phantom.h for the geometry and the motion.

#include "phantom/phantom.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>

#include "core/error.h"

namespace proheart {

namespace {

constexpr double kDeg = kPi / 180.0;

// Every scalar parameter with its JSON key and member pointer.
struct ScalarField {
  const char* key;
  double PhantomParams::*member;
};
constexpr ScalarField kScalars[] = {
    {"lv_endo_radius_mm", &PhantomParams::lv_endo_radius_mm},
    {"lv_endo_half_length_mm", &PhantomParams::lv_endo_half_length_mm},
    {"lv_wall_mm", &PhantomParams::lv_wall_mm},
    {"lv_apex_wall_mm", &PhantomParams::lv_apex_wall_mm},
    {"base_height_mm", &PhantomParams::base_height_mm},
    {"rv_center_x_mm", &PhantomParams::rv_center_x_mm},
    {"rv_center_z_mm", &PhantomParams::rv_center_z_mm},
    {"rv_radius_x_mm", &PhantomParams::rv_radius_x_mm},
    {"rv_radius_y_mm", &PhantomParams::rv_radius_y_mm},
    {"rv_half_length_mm", &PhantomParams::rv_half_length_mm},
    {"rv_wall_mm", &PhantomParams::rv_wall_mm},
    {"period_ms", &PhantomParams::period_ms},
    {"es_fraction", &PhantomParams::es_fraction},
    {"lv_ef", &PhantomParams::lv_ef},
    {"rv_ef", &PhantomParams::rv_ef},
    {"long_strain", &PhantomParams::long_strain},
    {"apex_cap_strain", &PhantomParams::apex_cap_strain},
    {"strain_ramp_mm", &PhantomParams::strain_ramp_mm},
    {"apex_rotation_deg", &PhantomParams::apex_rotation_deg},
    {"base_rotation_deg", &PhantomParams::base_rotation_deg},
};
struct VectorField {
  const char* key;
  std::array<double, 3> PhantomParams::*member;
};
constexpr VectorField kVectors[] = {
    {"center_mm", &PhantomParams::center_mm},
    {"long_axis", &PhantomParams::long_axis},
    {"rv_direction", &PhantomParams::rv_direction},
};

Vec3 vec(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }

// Adaptive Simpson on [a, b] with absolute tolerance tol.
double simpson_rec(const std::function<double(double)>& fn, double a, double b, double fa,
                   double fm, double fb, double whole, double tol, int depth) {
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = fn(lm), frm = fn(rm);
  const double left = (m - a) / 6 * (fa + 4 * flm + fm);
  const double right = (b - m) / 6 * (fm + 4 * frm + fb);
  const double diff = left + right - whole;
  if (depth <= 0 || std::abs(diff) <= 15 * tol) return left + right + diff / 15;
  return simpson_rec(fn, a, m, fa, flm, fm, left, tol / 2, depth - 1) +
         simpson_rec(fn, m, b, fm, frm, fb, right, tol / 2, depth - 1);
}
double adaptive_simpson(const std::function<double(double)>& fn, double a, double b, double tol) {
  // Start from 8 panels so that narrow features are not missed.
  double sum = 0;
  const int n = 8;
  for (int i = 0; i < n; ++i) {
    const double x0 = a + (b - a) * i / n, x1 = a + (b - a) * (i + 1) / n;
    const double f0 = fn(x0), f1 = fn(x1), fm = fn(0.5 * (x0 + x1));
    sum += simpson_rec(fn, x0, x1, f0, fm, f1, (x1 - x0) / 6 * (f0 + 4 * fm + f1), tol / n, 40);
  }
  return sum;
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n).
struct GaussLegendre {
  std::vector<double> x, w;
  explicit GaussLegendre(int n) : x(n), w(n) {
    for (int i = 0; i < n; ++i) {
      double t = std::cos(kPi * (i + 0.75) / (n + 0.5));
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = t;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * t * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        const double dp = n * (t * p1 - p0) / (t * t - 1);
        const double dt = p1 / dp;
        t -= dt;
        if (std::abs(dt) < 1e-16) {
          x[i] = t;
          w[i] = 2 / ((1 - t * t) * dp * dp);
          break;
        }
        x[i] = t;
        w[i] = 2 / ((1 - t * t) * dp * dp);
      }
    }
  }
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parameters

PhantomParams phantom_params_from_json(const nlohmann::json& j, const std::string& source) {
  PROHEART_REQUIRE(j.is_object(), source, "", "phantom parameters must be a JSON object");
  PhantomParams p;
  std::set<std::string> known;
  for (const auto& s : kScalars) known.insert(s.key);
  for (const auto& v : kVectors) known.insert(v.key);
  known.insert("lv_only");
  for (auto it = j.begin(); it != j.end(); ++it) {
    PROHEART_REQUIRE(known.count(it.key()), source, it.key(),
                     "unknown phantom parameter (see phantom_params_to_json for the keys)");
  }
  for (const auto& s : kScalars) {
    if (!j.contains(s.key)) continue;
    const auto& v = j.at(s.key);
    PROHEART_REQUIRE(v.is_number(), source, s.key, "expected a number, got " << v.dump());
    p.*s.member = v.get<double>();
    PROHEART_REQUIRE(std::isfinite(p.*s.member), source, s.key, "must be finite");
  }
  for (const auto& f : kVectors) {
    if (!j.contains(f.key)) continue;
    const auto& v = j.at(f.key);
    PROHEART_REQUIRE(v.is_array() && v.size() == 3, source, f.key,
                     "expected an array of 3 numbers, got " << v.dump());
    for (int i = 0; i < 3; ++i) {
      PROHEART_REQUIRE(v[i].is_number() && std::isfinite(v[i].get<double>()), source, f.key,
                       "expected an array of 3 finite numbers, got " << v.dump());
      (p.*f.member)[i] = v[i].get<double>();
    }
  }
  if (j.contains("lv_only")) {
    PROHEART_REQUIRE(j.at("lv_only").is_boolean(), source, "lv_only", "expected true or false, got " << j.at("lv_only").dump());
    p.lv_only = j.at("lv_only").get<bool>();
  }
  validate_phantom_params(p, source);
  return p;
}

PhantomParams read_phantom_params(const std::filesystem::path& path) {
  std::ifstream in(path);
  PROHEART_REQUIRE(in.good(), path.string(), "", "cannot open the phantom parameter file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), "", std::string("not valid JSON: ") + e.what());
  }
  return phantom_params_from_json(j, path.string());
}

nlohmann::json phantom_params_to_json(const PhantomParams& p) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& s : kScalars) j[s.key] = p.*s.member;
  for (const auto& v : kVectors) j[v.key] = p.*v.member;
  j["lv_only"] = p.lv_only;
  return j;
}

void validate_phantom_params(const PhantomParams& p, const std::string& src) {
  auto positive = [&](double v, const char* key) {
    PROHEART_REQUIRE(v > 0, src, key, "must be > 0, got " << v);
  };
  positive(p.lv_endo_radius_mm, "lv_endo_radius_mm");
  positive(p.lv_endo_half_length_mm, "lv_endo_half_length_mm");
  positive(p.lv_wall_mm, "lv_wall_mm");
  positive(p.lv_apex_wall_mm, "lv_apex_wall_mm");
  positive(p.rv_center_x_mm, "rv_center_x_mm");
  positive(p.rv_radius_x_mm, "rv_radius_x_mm");
  positive(p.rv_radius_y_mm, "rv_radius_y_mm");
  positive(p.rv_half_length_mm, "rv_half_length_mm");
  positive(p.rv_wall_mm, "rv_wall_mm");
  positive(p.period_ms, "period_ms");
  positive(p.strain_ramp_mm, "strain_ramp_mm");
  const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm, h = p.base_height_mm;
  PROHEART_REQUIRE(c > a, src, "lv_endo_half_length_mm",
                   "the LV must be prolate: half length " << c << " must exceed the radius " << a);
  PROHEART_REQUIRE(h > -c && h < c, src, "base_height_mm",
                   "the base plane must cut the LV endocardium: need " << -c << " < h < " << c
                                                                      << ", got " << h);
  PROHEART_REQUIRE(-c + p.strain_ramp_mm < h, src, "strain_ramp_mm",
                   "the strain ramp must end below the base plane (endo apex + ramp < base)");
  PROHEART_REQUIRE(p.es_fraction >= 0.05 && p.es_fraction <= 0.95, src, "es_fraction",
                   "must be in [0.05, 0.95], got " << p.es_fraction);
  PROHEART_REQUIRE(p.lv_ef >= 0 && p.lv_ef <= 0.9, src, "lv_ef", "must be in [0, 0.9], got " << p.lv_ef);
  PROHEART_REQUIRE(p.rv_ef >= 0 && p.rv_ef <= 0.9, src, "rv_ef", "must be in [0, 0.9], got " << p.rv_ef);
  PROHEART_REQUIRE(p.long_strain >= 0 && p.long_strain <= 0.6, src, "long_strain",
                   "must be in [0, 0.6], got " << p.long_strain);
  PROHEART_REQUIRE(p.apex_cap_strain >= 0 && p.apex_cap_strain <= 1, src, "apex_cap_strain",
                   "must be in [0, 1], got " << p.apex_cap_strain);
  PROHEART_REQUIRE(std::abs(p.apex_rotation_deg) <= 90, src, "apex_rotation_deg",
                   "must be within +-90 degrees, got " << p.apex_rotation_deg);
  PROHEART_REQUIRE(std::abs(p.base_rotation_deg) <= 90, src, "base_rotation_deg",
                   "must be within +-90 degrees, got " << p.base_rotation_deg);
  const Vec3 ax = vec(p.long_axis), rv = vec(p.rv_direction);
  PROHEART_REQUIRE(ax.norm() > 1e-9, src, "long_axis", "must be a non-zero vector");
  PROHEART_REQUIRE(rv.norm() > 1e-9 && rv.normalized().cross(ax.normalized()).norm() > 1e-3, src,
                   "rv_direction", "must be a non-zero vector not parallel to long_axis");
  const double C = c + p.lv_apex_wall_mm;
  if (p.lv_only) return;  // the RV's shape checks do not apply
  PROHEART_REQUIRE(p.rv_center_z_mm + p.rv_half_length_mm > h, src, "rv_half_length_mm",
                   "the RV must reach the base plane (rv_center_z_mm + rv_half_length_mm > base_height_mm)");
  PROHEART_REQUIRE(p.rv_center_z_mm - p.rv_half_length_mm - p.rv_wall_mm > -C, src,
                   "rv_half_length_mm", "the RV must end above the LV apex");
  // The shape checks below need the derived geometry: sample the rays.
  Phantom probe(p, src, true);
  const int nz = 120, nth = 180;
  for (int iz = 0; iz <= nz; ++iz) {
    const double z = -C + (h + C) * iz / nz;
    bool outside = false;  // once theta leaves the crescent it must not come back
    for (int it = 0; it <= nth; ++it) {
      const double th = kPi * it / nth;
      const RayIntervals r = probe.ray(th, z);
      double q0, q1;
      if (probe.ray_endo_raw(th, z, q0, q1) && q1 > r.q_lv_epi) {
        PROHEART_REQUIRE(q0 <= r.q_lv_epi, src, "rv_center_x_mm",
                         "the RV cavity must lie on the LV epicardium (a gap between LV and RV "
                         "walls at z = " << z << " mm, theta = " << th / kDeg
                                         << " deg); move the RV closer or make it larger");
      }
      if (probe.ray_epi_raw(th, z, q0, q1) && q1 > r.q_lv_epi) {
        PROHEART_REQUIRE(q0 <= r.q_lv_epi, src, "rv_center_x_mm",
                         "the RV free wall must join the LV epicardium (a gap at z = "
                             << z << " mm, theta = " << th / kDeg << " deg)");
      }
      if (!r.rv_cavity) outside = true;
      PROHEART_REQUIRE(!(outside && r.rv_cavity), src, "rv_radius_y_mm",
                       "the RV cavity must be one crescent facing +x in every slice (z = " << z
                           << " mm)");
    }
    PROHEART_REQUIRE(!probe.ray(kPi, z).rv_cavity, src, "rv_radius_y_mm",
                     "the RV must not wrap all around the LV");
  }
  PROHEART_REQUIRE(probe.ray(0, h).rv_cavity, src, "rv_center_x_mm",
                   "the RV cavity must reach the base plane on the +x side");
}

// ---------------------------------------------------------------------------------------------
// Phantom

Phantom::Phantom(const PhantomParams& params, const std::string& source) : Phantom(params, source, false) {}

Phantom::Phantom(const PhantomParams& params, const std::string& source, bool probe_only) : p_(params) {
  if (!probe_only) validate_phantom_params(p_, source);
  a_ = p_.lv_endo_radius_mm;
  c_ = p_.lv_endo_half_length_mm;
  A_ = a_ + p_.lv_wall_mm;
  C_ = c_ + p_.lv_apex_wall_mm;
  h_ = p_.base_height_mm;
  z_apex_ = -C_;
  const Vec3 ez = vec(p_.long_axis).normalized();
  Vec3 ex = vec(p_.rv_direction);
  ex = (ex - ex.dot(ez) * ez).normalized();
  const Vec3 ey = ez.cross(ex);
  R_.col(0) = ex;
  R_.col(1) = ey;
  R_.col(2) = ez;
  c0_ = vec(p_.center_mm);
  if (probe_only) return;
  v_lv0_ = truncated_spheroid_volume_ml(a_, c_, h_);
  if (p_.lv_only) {
    z_rv_bottom_ = h_;
    v_rv0_ = 0;
    v_myo_ = truncated_spheroid_volume_ml(A_, C_, h_) - v_lv0_;
    return;
  }
  // Bottom of the crescent: the lowest z with a cavity on theta = 0 (bisection).
  {
    double lo = p_.rv_center_z_mm - p_.rv_half_length_mm, hi = h_;
    for (int i = 0; i < 200 && hi - lo > 1e-13; ++i) {
      const double m = 0.5 * (lo + hi);
      (ray(0, m).rv_cavity ? hi : lo) = m;
    }
    z_rv_bottom_ = hi;
  }
  v_rv0_ = rv_volume_quadrature(false, 1e-10);
  const double v_rv_region = rv_volume_quadrature(true, 1e-10);
  v_myo_ = truncated_spheroid_volume_ml(A_, C_, h_) - v_lv0_ + v_rv_region - v_rv0_;
}

double Phantom::truncated_spheroid_volume_ml(double a, double c, double h) {
  // pi a^2 integral_{-c}^{h} (1 - z^2/c^2) dz
  return kPi * a * a * ((h + c) - (h * h * h + c * c * c) / (3 * c * c)) / 1000.0;
}

double Phantom::activation(double t) const {
  double ph = std::fmod(t / p_.period_ms, 1.0);
  if (ph < 0) ph += 1;
  const double es = p_.es_fraction;
  if (ph <= es) return 0.5 * (1 - std::cos(kPi * ph / es));
  return 0.5 * (1 + std::cos(kPi * (ph - es) / (1 - es)));
}

double Phantom::g_slope(double z, double f) const {
  const double z1 = -c_, ramp = p_.strain_ramp_mm, ec = p_.apex_cap_strain, el = p_.long_strain;
  double e;
  if (z <= z1) e = ec;
  else if (z >= z1 + ramp) e = -el;
  else e = ec + (-el - ec) * (z - z1) / ramp;
  return 1 + f * e;
}

double Phantom::G(double z, double f) const {
  const double z1 = -c_, R = p_.strain_ramp_mm, ec = p_.apex_cap_strain, el = p_.long_strain;
  const double z2 = z1 + R;
  const double E1 = ec * (z1 - z_apex_);
  double E;
  if (z <= z1) {
    E = ec * (z - z_apex_);
  } else if (z < z2) {
    const double u = z - z1;
    E = E1 + ec * u - (el + ec) * u * u / (2 * R);
  } else {
    const double E2 = E1 + ec * R - (el + ec) * R / 2;
    E = E2 - el * (z - z2);
  }
  return z + f * E;
}

double Phantom::G_inverse(double zp, double f) const {
  const double z1 = -c_, R = p_.strain_ramp_mm, ec = p_.apex_cap_strain, el = p_.long_strain;
  const double z2 = z1 + R;
  const double G1 = G(z1, f), G2 = G(z2, f);
  if (zp <= G1) return z_apex_ + (zp - z_apex_) / (1 + f * ec);
  if (zp >= G2) return z2 + (zp - G2) / (1 - f * el);
  const double a2 = -f * (el + ec) / (2 * R), a1 = 1 + f * ec, a0 = G1 - zp;
  const double disc = std::max(0.0, a1 * a1 - 4 * a2 * a0);
  return z1 + (-2 * a0) / (a1 + std::sqrt(disc));
}

bool Phantom::ray_ellipsoid(double cs, double sn, double z, double ax, double ay, double cz,
                            double& q0, double& q1) const {
  const double xr = p_.rv_center_x_mm, dz = (z - p_.rv_center_z_mm) / cz;
  const double k = 1 - dz * dz;
  if (k <= 0) return false;
  const double al = cs * cs / (ax * ax) + sn * sn / (ay * ay);
  const double be = cs * xr / (ax * ax);
  const double ga = xr * xr / (ax * ax) - k;
  const double D = be * be - al * ga;
  if (D <= 0) return false;
  const double rp = (be + std::sqrt(D)) / al;
  if (rp <= 0) return false;
  const double rm = ga / (al * rp);  // product of the roots is ga / al
  q0 = rm > 0 ? rm * rm : 0;
  q1 = rp * rp;
  return true;
}

bool Phantom::ray_endo_raw(double theta, double z, double& q0, double& q1) const {
  return ray_ellipsoid(std::cos(theta), std::sin(theta), z, p_.rv_radius_x_mm, p_.rv_radius_y_mm,
                       p_.rv_half_length_mm, q0, q1);
}
bool Phantom::ray_epi_raw(double theta, double z, double& q0, double& q1) const {
  const double t = p_.rv_wall_mm;
  return ray_ellipsoid(std::cos(theta), std::sin(theta), z, p_.rv_radius_x_mm + t, p_.rv_radius_y_mm + t,
                       p_.rv_half_length_mm + t, q0, q1);
}

RayIntervals Phantom::ray(double theta, double z) const {
  return ray_cs(std::cos(theta), std::sin(theta), z, true);
}

RayIntervals Phantom::ray_cs(double cs, double sn, double z, bool with_outer) const {
  RayIntervals r;
  r.q_lv_endo = a_ * a_ * std::max(0.0, 1 - z * z / (c_ * c_));
  r.q_lv_epi = A_ * A_ * std::max(0.0, 1 - z * z / (C_ * C_));
  double q0, q1;
  if (p_.lv_only) {
    r.q_rv_in = r.q_rv_out = r.q_outer = r.q_lv_epi;
    return r;
  }
  if (ray_ellipsoid(cs, sn, z, p_.rv_radius_x_mm, p_.rv_radius_y_mm, p_.rv_half_length_mm, q0, q1)) {
    r.q_rv_in = std::max(r.q_lv_epi, q0);
    r.q_rv_out = q1;
    r.rv_cavity = r.q_rv_out > r.q_rv_in;
  }
  if (!r.rv_cavity) r.q_rv_in = r.q_rv_out = r.q_lv_epi;
  r.q_outer = r.q_lv_epi;
  if (with_outer) {
    const double t = p_.rv_wall_mm;
    if (ray_ellipsoid(cs, sn, z, p_.rv_radius_x_mm + t, p_.rv_radius_y_mm + t, p_.rv_half_length_mm + t, q0, q1))
      r.q_outer = std::max(r.q_outer, q1);
  }
  return r;
}

double Phantom::F(double q, const RayIntervals& r, double f, double g) const {
  const double s2 = (1 - p_.lv_ef * f) / g, ig = 1 / g, k = (1 - p_.rv_ef * f) / g;
  const double qe = r.q_lv_endo;
  if (q <= qe) return s2 * q;
  double v = s2 * qe + ig * (q - qe);
  if (r.rv_cavity && q > r.q_rv_in) v -= (ig - k) * (std::min(q, r.q_rv_out) - r.q_rv_in);
  return v;
}

double Phantom::F_inverse(double qp, const RayIntervals& r, double f, double g) const {
  const double s2 = (1 - p_.lv_ef * f) / g, k = (1 - p_.rv_ef * f) / g;
  const double qe = r.q_lv_endo;
  const double qpe = s2 * qe;
  if (qp <= qpe) return qp / s2;
  if (r.rv_cavity) {
    const double qp_in = qpe + (r.q_rv_in - qe) / g;
    if (qp <= qp_in) return qe + g * (qp - qpe);
    const double qp_out = qp_in + k * (r.q_rv_out - r.q_rv_in);
    if (qp <= qp_out) return r.q_rv_in + (qp - qp_in) / k;
    return r.q_rv_out + g * (qp - qp_out);
  }
  return qe + g * (qp - qpe);
}

double Phantom::dF_dq(double q, const RayIntervals& r, double f, double g) const {
  if (q < r.q_lv_endo) return (1 - p_.lv_ef * f) / g;
  if (r.rv_cavity && q > r.q_rv_in && q < r.q_rv_out) return (1 - p_.rv_ef * f) / g;
  return 1 / g;
}

double Phantom::rotation_deg(double z, double t) const {
  const double f = activation(t);
  return f * (p_.apex_rotation_deg +
              (p_.base_rotation_deg - p_.apex_rotation_deg) * (z - z_apex_) / (h_ - z_apex_));
}

Vec3 Phantom::forward_local(const Vec3& X, double t) const {
  const double f = activation(t);
  const double q = X.x() * X.x() + X.y() * X.y();
  const double r = std::sqrt(q);
  const double cs = r > 0 ? X.x() / r : 1, sn = r > 0 ? X.y() / r : 0;
  const double z = X.z();
  const double g = g_slope(z, f);
  const double qp = F(q, ray_cs(cs, sn, z, false), f, g);
  // theta' = theta - psi: rotate the unit direction by -psi.
  const double psi = rotation_deg(z, t) * kDeg;
  const double cp = std::cos(psi), sp = std::sin(psi);
  const double rp = std::sqrt(std::max(0.0, qp));
  return Vec3(rp * (cs * cp + sn * sp), rp * (sn * cp - cs * sp), G(z, f));
}

Vec3 Phantom::inverse_local(const Vec3& x, double t) const {
  const double f = activation(t);
  const double z = G_inverse(x.z(), f);
  const double qp = x.x() * x.x() + x.y() * x.y();
  const double rp = std::sqrt(qp);
  const double c1 = rp > 0 ? x.x() / rp : 1, s1 = rp > 0 ? x.y() / rp : 0;
  // theta = theta' + psi.
  const double psi = rotation_deg(z, t) * kDeg;
  const double cp = std::cos(psi), sp = std::sin(psi);
  const double cs = c1 * cp - s1 * sp, sn = s1 * cp + c1 * sp;
  const double g = g_slope(z, f);
  const double q = F_inverse(qp, ray_cs(cs, sn, z, false), f, g);
  const double r = std::sqrt(std::max(0.0, q));
  return Vec3(r * cs, r * sn, z);
}

Vec3 Phantom::forward(const Vec3& X, double t) const { return to_world(forward_local(to_local(X), t)); }
Vec3 Phantom::inverse(const Vec3& x, double t) const { return to_world(inverse_local(to_local(x), t)); }

Mat3 Phantom::jacobian(const Vec3& X, double t) const {
  Mat3 J;
  const double h = 1e-5;
  for (int k = 0; k < 3; ++k) {
    Vec3 d = Vec3::Zero();
    d[k] = h;
    J.col(k) = (forward(X + d, t) - forward(X - d, t)) / (2 * h);
  }
  return J;
}

double Phantom::jacobian_determinant(const Vec3& Xw, double t) const {
  const Vec3 X = to_local(Xw);
  const double f = activation(t);
  const double g = g_slope(X.z(), f);
  const double q = X.x() * X.x() + X.y() * X.y();
  const double r = std::sqrt(q);
  return g * dF_dq(q, ray_cs(r > 0 ? X.x() / r : 1, r > 0 ? X.y() / r : 0, X.z(), false), f, g);
}

Vec3 Phantom::apex_endo(double t) const { return to_world(Vec3(0, 0, G(-c_, activation(t)))); }
Vec3 Phantom::base_center(double t) const { return to_world(Vec3(0, 0, G(h_, activation(t)))); }

std::int32_t Phantom::label_ed_local(const Vec3& X, bool* rv_wall) const {
  if (rv_wall) *rv_wall = false;
  const double z = X.z();
  if (z > h_) return kPhantomBackground;
  const double q = X.x() * X.x() + X.y() * X.y();
  if (q / (a_ * a_) + z * z / (c_ * c_) <= 1) return kPhantomLVBlood;
  if (q / (A_ * A_) + z * z / (C_ * C_) <= 1) return kPhantomMyocardium;
  if (p_.lv_only) return kPhantomBackground;
  auto inside = [&](double t) {
    const double dx = (X.x() - p_.rv_center_x_mm) / (p_.rv_radius_x_mm + t);
    const double dy = X.y() / (p_.rv_radius_y_mm + t);
    const double dz = (z - p_.rv_center_z_mm) / (p_.rv_half_length_mm + t);
    return dx * dx + dy * dy + dz * dz <= 1;
  };
  if (inside(0)) return kPhantomRVBlood;
  if (inside(p_.rv_wall_mm)) {
    if (rv_wall) *rv_wall = true;
    return kPhantomMyocardium;
  }
  return kPhantomBackground;
}

std::int32_t Phantom::label_at(const Vec3& x, double t) const {
  return label_ed_local(inverse_local(to_local(x), t));
}

double Phantom::rv_half_angle(double z) const {
  if (!ray(0, z).rv_cavity) return 0;
  double lo = 0, hi = kPi;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double m = 0.5 * (lo + hi);
    (ray(m, z).rv_cavity ? lo : hi) = m;
  }
  return lo;
}

double Phantom::rv_epi_half_angle(double z) const {
  auto out = [&](double th) {
    const RayIntervals r = ray(th, z);
    return r.q_outer > r.q_lv_epi;
  };
  if (!out(0)) return 0;
  double lo = 0, hi = kPi;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double m = 0.5 * (lo + hi);
    (out(m) ? lo : hi) = m;
  }
  return lo;
}

double Phantom::rv_volume_quadrature(bool epi, double tol) const {
  // V = integral dz integral_{-w}^{w} (q_hi - q_lo)/2 dtheta = integral dz integral_0^w (q_hi - q_lo).
  // In theta the integrand is smooth on [0, w] (the crescent tips are transversal crossings of
  // the RV ellipsoid with the LV epicardium), so Gauss-Legendre converges fast; in z adaptive
  // Simpson after z = z_b + (h - z_b) s^2, which smooths the onset at the crescent bottom.
  static const GaussLegendre gl(48);
  auto area = [&](double z) {
    const double w = epi ? rv_epi_half_angle(z) : rv_half_angle(z);
    if (w <= 0) return 0.0;
    double s = 0;
    for (std::size_t i = 0; i < gl.x.size(); ++i) {
      const double th = 0.5 * w * (gl.x[i] + 1);
      const RayIntervals r = ray(th, z);
      const double d = epi ? r.q_outer - r.q_lv_epi : (r.rv_cavity ? r.q_rv_out - r.q_rv_in : 0.0);
      s += gl.w[i] * std::max(0.0, d);
    }
    return 0.5 * w * s;
  };
  // Bottom of the region.
  double zb;
  {
    auto has = [&](double z) {
      const RayIntervals r = ray(0, z);
      return epi ? r.q_outer > r.q_lv_epi : r.rv_cavity;
    };
    double lo = p_.rv_center_z_mm - p_.rv_half_length_mm - (epi ? p_.rv_wall_mm : 0), hi = h_;
    for (int i = 0; i < 200 && hi - lo > 1e-13; ++i) {
      const double m = 0.5 * (lo + hi);
      (has(m) ? hi : lo) = m;
    }
    zb = lo;
  }
  const double L = h_ - zb;
  auto integrand = [&](double s) { return area(zb + L * s * s) * 2 * L * s; };
  // Scale the tolerance by a rough magnitude of the result.
  const double rough = adaptive_simpson(integrand, 0, 1, 1e-3 * L * A_ * A_);
  return adaptive_simpson(integrand, 0, 1, tol * std::max(rough, 1.0)) / 1000.0;
}

double phantom_rv_volume_quadrature(const Phantom& ph, bool epi, double tol) {
  return ph.rv_volume_quadrature(epi, tol);
}

}  // namespace proheart
