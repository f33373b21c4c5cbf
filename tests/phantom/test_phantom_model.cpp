// Tests of the phantom's geometry, motion and volumes against independent computations:
// Cartesian chord integration, Monte-Carlo counts, finite differences, geometric angles.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "oblique_phantom.h"
#include "core/error.h"
#include "phantom/phantom.h"

namespace proheart {
namespace {


// A phantom placed obliquely in the world, so that the world<->local frame is exercised.
using test::oblique_params;

// Simpson's rule with n (even) intervals.
template <class Fn>
double simpson(Fn&& f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += f(a + i * h) * (i % 2 ? 4 : 2);
  return s * h / 3;
}

TEST(PhantomModel, DefaultSizesAreHuman) {
  Phantom ph;
  std::printf("LV EDV %.4f mL, RV EDV %.4f mL, myocardium %.3f mL, ES at %.0f ms\n", ph.lv_edv_ml(),
              ph.rv_edv_ml(), ph.myocardium_volume_ml(), ph.es_time_ms());
  EXPECT_GE(ph.lv_edv_ml(), 120);
  EXPECT_LE(ph.lv_edv_ml(), 150);
  EXPECT_GE(ph.rv_edv_ml(), ph.lv_edv_ml());
  EXPECT_LE(ph.rv_edv_ml(), 1.3 * ph.lv_edv_ml());
  EXPECT_NEAR(ph.lv_volume_ml(ph.es_time_ms()) / ph.lv_edv_ml(), 0.4, 1e-12);
  EXPECT_GE(ph.es_time_ms(), 350);
  EXPECT_LE(ph.es_time_ms(), 400);
}

// The LV closed form against a Simpson integral of the slice areas, and the RV quadrature (ray
// intervals in polar coordinates) against an independent Cartesian integration: in a slice z,
// along each line x = const the RV ellipse chord and the LV epicardium chord are both centred on
// y = 0, so the RV cavity's chord length is 2 max(0, y_ellipse - y_circle).
TEST(PhantomModel, VolumesAgainstIndependentIntegration) {
  Phantom ph;
  const PhantomParams& p = ph.params();
  const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm, h = p.base_height_mm;
  const double lv = simpson([&](double z) { return kPi * a * a * (1 - z * z / (c * c)); }, -c, h, 2000) / 1000;
  EXPECT_NEAR(ph.lv_edv_ml(), lv, 1e-9 * lv);

  const double A = a + p.lv_wall_mm, C = c + p.lv_apex_wall_mm;
  auto rv_region = [&](double t_wall) {
    const double ax = p.rv_radius_x_mm + t_wall, ay = p.rv_radius_y_mm + t_wall, cz = p.rv_half_length_mm + t_wall;
    auto slice = [&](double z) {
      const double k = 1 - std::pow((z - p.rv_center_z_mm) / cz, 2);
      if (k <= 0) return 0.0;
      const double R2 = A * A * std::max(0.0, 1 - z * z / (C * C));
      const double x0 = p.rv_center_x_mm - ax * std::sqrt(k), x1 = p.rv_center_x_mm + ax * std::sqrt(k);
      auto chord = [&](double x) {
        const double ye = ay * std::sqrt(std::max(0.0, k - std::pow((x - p.rv_center_x_mm) / ax, 2)));
        const double yc = std::sqrt(std::max(0.0, R2 - x * x));
        return 2 * std::max(0.0, ye - yc);
      };
      return simpson(chord, x0, x1, 4000);
    };
    return simpson(slice, p.rv_center_z_mm - cz, h, 4000) / 1000;
  };
  const double rv = rv_region(0);
  std::printf("RV EDV: quadrature %.9f mL, Cartesian chords %.9f mL (rel %.2e)\n", ph.rv_edv_ml(), rv,
              std::abs(ph.rv_edv_ml() - rv) / rv);
  EXPECT_NEAR(ph.rv_edv_ml(), rv, 2e-5 * rv);  // limited by the chord integration's kinks
  // The quadrature converged: a 1000x tighter tolerance changes it by < 1e-8.
  const double fine = phantom_rv_volume_quadrature(ph, false, 1e-13);
  EXPECT_NEAR(ph.rv_edv_ml(), fine, 1e-8 * fine);
  const double myo = Phantom::truncated_spheroid_volume_ml(A, C, h) - lv + rv_region(p.rv_wall_mm) - rv;
  EXPECT_NEAR(ph.myocardium_volume_ml(), myo, 2e-5 * myo);
}

// Monte-Carlo counts of each label through label_at (so through the inverse map) at ED and ES,
// against the analytic volumes; tolerance 4 binomial standard errors.
TEST(PhantomModel, MonteCarloVolumesAtEdAndEs) {
  Phantom ph(oblique_params());
  std::mt19937_64 rng(7);
  const double L = 95;  // half-size (mm) of a cube around the centre holding the heart
  std::uniform_real_distribution<double> U(-L, L);
  const int N = 1000000;
  for (double t : {0.0, ph.es_time_ms(), 700.0}) {
    int count[4] = {0, 0, 0, 0};
    for (int i = 0; i < N; ++i) {
      const Vec3 x = ph.center() + Vec3(U(rng), U(rng), U(rng));
      ++count[ph.label_at(x, t)];
    }
    const double box = std::pow(2 * L, 3) / 1000;
    auto check = [&](int label, double truth) {
      const double pr = static_cast<double>(count[label]) / N;
      const double est = pr * box, se = std::sqrt(pr * (1 - pr) / N) * box;
      std::printf("t=%5.0f label %d: MC %.2f +- %.2f mL, analytic %.2f mL\n", t, label, est, se, truth);
      EXPECT_NEAR(est, truth, 4 * se) << "label " << label << " at t=" << t;
    };
    check(kPhantomLVBlood, ph.lv_volume_ml(t));
    check(kPhantomRVBlood, ph.rv_volume_ml(t));
    check(kPhantomMyocardium, ph.myocardium_volume_ml());
  }
}

TEST(PhantomModel, EjectionFractionsAndTimeCourse) {
  Phantom ph;
  const double es = ph.es_time_ms();
  EXPECT_NEAR(1 - ph.lv_volume_ml(es) / ph.lv_volume_ml(0), 0.60, 1e-12);
  EXPECT_NEAR(1 - ph.rv_volume_ml(es) / ph.rv_volume_ml(0), 0.55, 1e-12);
  // ES is the minimum over a fine sampling of the cycle, and the course is continuous/periodic.
  double vmin = 1e300, tmin = -1;
  for (int k = 0; k <= 10000; ++k) {
    const double t = ph.period_ms() * k / 10000;
    if (ph.lv_volume_ml(t) < vmin) {
      vmin = ph.lv_volume_ml(t);
      tmin = t;
    }
    if (k > 0) {
      EXPECT_LT(std::abs(ph.activation(t) - ph.activation(t - 0.1)), 0.01);
    }
  }
  EXPECT_NEAR(tmin, es, 0.2);
  EXPECT_NEAR(ph.activation(ph.period_ms()), 0, 1e-12);
  EXPECT_NEAR(ph.activation(-ph.period_ms() + es), 1, 1e-12);
}

TEST(PhantomModel, ForwardInverseIdentity) {
  Phantom ph(oblique_params());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-90, 90), T(0, 1000);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const Vec3 X = ph.center() + Vec3(U(rng), U(rng), U(rng));
    const double t = T(rng);
    worst = std::max(worst, (ph.inverse(ph.forward(X, t), t) - X).norm());
    worst = std::max(worst, (ph.forward(ph.inverse(X, t), t) - X).norm());
  }
  std::printf("max |inverse(forward(X)) - X|, |forward(inverse(x)) - x| = %.3g mm\n", worst);
  EXPECT_LT(worst, 1e-9);
  // ED is the identity.
  const Vec3 X = ph.center() + Vec3(10, 20, -30);
  EXPECT_LT((ph.forward(X, 0) - X).norm(), 1e-12);
}

// The analytic Jacobian determinant against the determinant of the finite-difference Jacobian,
// and volume conservation: det = 1 in the myocardium at every time.
TEST(PhantomModel, JacobianDeterminant) {
  Phantom ph(oblique_params());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-70, 70);
  int checked = 0, myo = 0, agree = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 X = ph.center() + Vec3(U(rng), U(rng), U(rng));
    const double t = ph.es_time_ms();
    const double d_fd = ph.jacobian(X, t).determinant();
    const double d = ph.jacobian_determinant(X, t);
    ++checked;
    if (std::abs(d_fd - d) < 1e-5 * d) ++agree;  // fails only within 1e-5 mm of a kink
    if (ph.label_at(X, 0) == kPhantomMyocardium) {
      ++myo;
      EXPECT_DOUBLE_EQ(d, 1.0);
    }
  }
  EXPECT_GT(myo, 1000);
  EXPECT_GE(agree, checked - 10);
}

// Rotation: the angle, seen from the apex, between a material point's ED and ES positions
// about the long axis, measured geometrically.
TEST(PhantomModel, RotationSignsAndMagnitudes) {
  Phantom ph(oblique_params());
  const double es = ph.es_time_ms();
  const Vec3 n = -ph.long_axis();  // toward the viewer standing at the apex
  auto measured = [&](double z_local, double theta) {
    const PhantomParams& p = ph.params();
    const double A = p.lv_endo_radius_mm + p.lv_wall_mm - 3;
    const double C = p.lv_endo_half_length_mm + p.lv_apex_wall_mm;
    const double r = A * std::sqrt(std::max(0.05, 1 - z_local * z_local / (C * C)));
    const Vec3 X = ph.to_world(Vec3(r * std::cos(theta), r * std::sin(theta), z_local));
    const Vec3 x = ph.forward(X, es);
    auto perp = [&](const Vec3& v) {
      const Vec3 d = v - ph.center();
      return Vec3(d - d.dot(n) * n);
    };
    const Vec3 u = perp(X), w = perp(x);
    return std::atan2(u.cross(w).dot(n), u.dot(w)) * 180 / kPi;
  };
  const double apex = ph.apex_level_mm() + 1e-9, base = ph.base_level_mm(), eq = 0;
  for (double th : {0.3, 2.0, -2.5}) {
    EXPECT_NEAR(measured(apex + 2, th), ph.rotation_deg(apex + 2, es), 1e-9);
    EXPECT_NEAR(measured(base, th), ph.rotation_deg(base, es), 1e-9);
    EXPECT_NEAR(measured(eq, th), ph.rotation_deg(eq, es), 1e-9);
  }
  EXPECT_GT(measured(apex + 2, 1.0), 9);   // counter-clockwise seen from the apex
  EXPECT_LT(measured(base, 1.0), -2.9);    // clockwise
  EXPECT_NEAR(ph.rotation_deg(apex, es), 10, 1e-6);
  EXPECT_NEAR(ph.rotation_deg(base, es), -3, 1e-12);
  EXPECT_NEAR(ph.rotation_deg(apex, 0), 0, 1e-12);
}

// Base moves toward the (fixed) apex; the wall thickens at the equator and at the apex.
TEST(PhantomModel, ShorteningAndThickening) {
  Phantom ph;
  const double es = ph.es_time_ms();
  const Vec3 apex = ph.apex_epi();
  const double l_ed = (ph.base_center(0) - apex).norm(), l_es = (ph.base_center(es) - apex).norm();
  std::printf("apex-base %.2f -> %.2f mm (%.1f%% shortening)\n", l_ed, l_es, 100 * (1 - l_es / l_ed));
  EXPECT_LT(l_es, l_ed - 8);
  EXPECT_LT((ph.forward(apex, es) - apex).norm(), 1e-9);
  const PhantomParams& p = ph.params();
  const double a = p.lv_endo_radius_mm, A = a + p.lv_wall_mm;
  const double t_ed = A - a;
  const double t_es = ph.forward(Vec3(A, 0, 0), es).head<2>().norm() - ph.forward(Vec3(a, 0, 0), es).head<2>().norm();
  const double cap_ed = p.lv_apex_wall_mm;
  const double cap_es = ph.apex_endo(es).z() - apex.z();
  std::printf("equatorial wall %.2f -> %.2f mm, apical cap %.2f -> %.2f mm\n", t_ed, t_es, cap_ed, cap_es);
  EXPECT_GT(t_es, 1.3 * t_ed);
  EXPECT_GT(cap_es, cap_ed);
}

TEST(PhantomModel, BadParameters) {
  using nlohmann::json;
  auto bad = [](const json& j, const std::string& field) {
    try {
      phantom_params_from_json(j, "p.json");
      ADD_FAILURE() << "accepted " << j.dump();
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "p.json");
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  bad({{"lv_radius", 20}}, "lv_radius");
  bad({{"lv_ef", 1.2}}, "lv_ef");
  bad({{"lv_ef", "high"}}, "lv_ef");
  bad({{"lv_endo_radius_mm", -3}}, "lv_endo_radius_mm");
  bad({{"lv_endo_radius_mm", 60}}, "lv_endo_half_length_mm");
  bad({{"base_height_mm", 80}}, "base_height_mm");
  bad({{"long_axis", {0, 0}}}, "long_axis");
  bad({{"rv_direction", {0, 0, 2}}}, "rv_direction");
  bad({{"period_ms", 0}}, "period_ms");
  bad({{"rv_center_x_mm", 60}}, "rv_center_x_mm");  // RV detached from the septum
  bad(json::array({1, 2}), "");
  // Round trip of the defaults.
  const PhantomParams p = phantom_params_from_json(phantom_params_to_json(PhantomParams{}));
  EXPECT_EQ(phantom_params_to_json(p), phantom_params_to_json(PhantomParams{}));
}

}  // namespace
}  // namespace proheart
