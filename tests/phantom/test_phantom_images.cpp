// Tests of the phantom's surfaces, distance, rendering and the make-phantom tool.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <unordered_map>
#include <numbers>
#include <random>

#include "oblique_phantom.h"
#include "core/error.h"
#include "core/log.h"
#include "phantom/phantom.h"
#include "phantom/phantom_render.h"
#include "phantom/phantom_surfaces.h"
#include "test_support.h"

namespace proheart {
namespace {


double signed_volume_ml(const TriMesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    v += a.dot(b.cross(c)) / 6;
  }
  return v / 1000;
}

// Every directed edge appears once and its reverse once: closed, manifold, consistently oriented.
bool closed_and_consistent(const TriMesh& m, std::string* why) {
  std::unordered_map<std::uint64_t, int> directed;
  auto key = [](int a, int b) { return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b); };
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[key(m.F(f, k), m.F(f, (k + 1) % 3))];
  for (const auto& [e, n] : directed) {
    if (n != 1) {
      *why = "directed edge used " + std::to_string(n) + " times";
      return false;
    }
    const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
    if (!directed.count(key(b, a))) {
      *why = "boundary edge " + std::to_string(a) + "-" + std::to_string(b);
      return false;
    }
  }
  return true;
}

using test::oblique_params;

TEST(PhantomSurfaces, ClosedOutwardAndVolumes) {
  Phantom ph(oblique_params());
  for (double t : {0.0, ph.es_time_ms(), 650.0}) {
    const PhantomSurfaces s = phantom_surfaces(ph, t, {1.0});
    std::string why;
    const TriMesh lv = phantom_cavity_surface(s, false), rv = phantom_cavity_surface(s, true);
    const TriMesh myo = phantom_myocardium_surface(s);
    ASSERT_TRUE(closed_and_consistent(lv, &why)) << "LV cavity: " << why;
    ASSERT_TRUE(closed_and_consistent(rv, &why)) << "RV cavity: " << why;
    ASSERT_TRUE(closed_and_consistent(myo, &why)) << "myocardium: " << why;
    const double vl = signed_volume_ml(lv), vr = signed_volume_ml(rv), vm = signed_volume_ml(myo);
    std::printf("t=%4.0f mesh volumes LV %.3f (analytic %.3f), RV %.3f (%.3f), myo %.3f (%.3f)\n", t, vl,
                ph.lv_volume_ml(t), vr, ph.rv_volume_ml(t), vm, ph.myocardium_volume_ml());
    // Chords cut inside a convex surface: the mesh volume is slightly smaller, by ~edge^2/(8R)
    // relative per unit radius; 1 mm edges on radii >= 15 mm give < 0.5%.
    EXPECT_NEAR(vl, ph.lv_volume_ml(t), 5e-3 * ph.lv_volume_ml(t));
    EXPECT_NEAR(vr, ph.rv_volume_ml(t), 5e-3 * ph.rv_volume_ml(t));
    EXPECT_NEAR(vm, ph.myocardium_volume_ml(), 5e-3 * ph.myocardium_volume_ml());
    // The named parts are outward of the myocardium: lv_endo's normals point into the cavity.
    EXPECT_LT(signed_volume_ml(merge_identical_vertices(concatenate({&s.lv_endo}))), 0);
  }
  // Convergence: halving the edge shrinks the LV volume error by about 4.
  const double e1 = std::abs(signed_volume_ml(phantom_cavity_surface(phantom_surfaces(ph, 0, {2.0}), false)) - ph.lv_edv_ml());
  const double e2 = std::abs(signed_volume_ml(phantom_cavity_surface(phantom_surfaces(ph, 0, {1.0}), false)) - ph.lv_edv_ml());
  std::printf("LV mesh volume error: edge 2 mm %.4f mL, 1 mm %.4f mL (ratio %.2f)\n", e1, e2, e1 / e2);
  EXPECT_GT(e1 / e2, 3.0);
}

// The LV-only variant (issue 12: an LV as short-axis contours outline it): no RV label, the
// myocardium is the LV wall alone (the shell between the two truncated spheroids), its
// surfaces are closed without an RV and enclose the analytic volumes, and the LV moves as in the
// biventricular phantom.
TEST(PhantomSurfaces, LvOnlyIsTheLvWallAlone) {
  PhantomParams p = oblique_params();
  p.lv_only = true;
  const Phantom ph(p), bi(oblique_params());
  const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm, h = p.base_height_mm;
  const double shell = Phantom::truncated_spheroid_volume_ml(a + p.lv_wall_mm, c + p.lv_apex_wall_mm, h) -
                       Phantom::truncated_spheroid_volume_ml(a, c, h);
  EXPECT_NEAR(ph.myocardium_volume_ml(), shell, 1e-12 * shell);
  EXPECT_EQ(ph.rv_edv_ml(), 0.0);
  EXPECT_EQ(ph.rv_ef(), 0.0);
  for (double t : {0.0, ph.es_time_ms(), 650.0}) {
    EXPECT_DOUBLE_EQ(ph.lv_volume_ml(t), bi.lv_volume_ml(t));
    const PhantomSurfaces s = phantom_surfaces(ph, t, {1.0});
    EXPECT_EQ(s.rv_endo.F.rows(), 0);
    std::string why;
    const TriMesh lv = phantom_cavity_surface(s, false), myo = phantom_myocardium_surface(s);
    ASSERT_TRUE(closed_and_consistent(lv, &why)) << "LV cavity: " << why;
    ASSERT_TRUE(closed_and_consistent(myo, &why)) << "myocardium: " << why;
    EXPECT_NEAR(signed_volume_ml(lv), ph.lv_volume_ml(t), 5e-3 * ph.lv_volume_ml(t));
    EXPECT_NEAR(signed_volume_ml(myo), ph.myocardium_volume_ml(), 5e-3 * ph.myocardium_volume_ml());
  }
  // The rendered labels: no RV blood, and the voxel volumes converge on the analytic ones.
  const Labels3 L = render_phantom_labels(ph, phantom_default_geometry(ph, Vec3::Constant(1.0), 4), 0);
  std::size_t n[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < L.size(); ++i) ++n[L[i]];
  EXPECT_EQ(n[kPhantomRVBlood], 0u);
  const double voxel_ml = std::abs(L.geometry().affine.block<3, 3>(0, 0).determinant()) / 1000;
  EXPECT_NEAR(n[kPhantomLVBlood] * voxel_ml, ph.lv_edv_ml(), 0.01 * ph.lv_edv_ml());
  EXPECT_NEAR(n[kPhantomMyocardium] * voxel_ml, ph.myocardium_volume_ml(), 0.01 * ph.myocardium_volume_ml());
}

// Vertices lie on the exact boundary: just inside and just outside along the vertex's
// neighbourhood the labels differ.
TEST(PhantomSurfaces, VerticesOnTheBoundary) {
  Phantom ph(oblique_params());
  const double t = ph.es_time_ms();
  const PhantomSurfaces s = phantom_surfaces(ph, t, {2.0});
  const TriMesh endo = s.lv_endo;
  int checked = 0;
  for (Eigen::Index i = 0; i < endo.V.rows(); i += 7) {
    const Vec3 x = endo.V.row(i);
    const Vec3 X = ph.to_local(ph.inverse(x, t));
    const PhantomParams& p = ph.params();
    const double r = X.x() * X.x() + X.y() * X.y();
    const double v = r / std::pow(p.lv_endo_radius_mm, 2) + X.z() * X.z() / std::pow(p.lv_endo_half_length_mm, 2);
    if (X.z() > p.base_height_mm - 1e-9) continue;  // rim
    EXPECT_NEAR(v, 1.0, 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

// Distance to the boundary against an exact computation: at ED, for points inside the LV cavity
// near its centre, the nearest boundary is the LV endo spheroid; the distance from (rho, z) to the
// ellipse (a sin u, -c cos u) is found by a dense search in u refined by golden sections.
TEST(PhantomSurfaces, DistanceToBoundary) {
  PhantomParams p;
  Phantom ph(p);
  PhantomBoundaryDistance dist(ph, 0, 0.5);
  const double a = p.lv_endo_radius_mm, c = p.lv_endo_half_length_mm;
  auto exact = [&](double rho, double z) {
    auto d2 = [&](double u) { return std::pow(rho - a * std::sin(u), 2) + std::pow(z + c * std::cos(u), 2); };
    double best = 0, bu = 0;
    for (int i = 0; i <= 20000; ++i) {
      const double u = kPi * i / 20000;
      if (i == 0 || d2(u) < best) best = d2(u), bu = u;
    }
    double lo = std::max(0.0, bu - kPi / 20000), hi = std::min(kPi, bu + kPi / 20000);
    for (int it = 0; it < 100; ++it) {
      const double m1 = lo + (hi - lo) * 0.382, m2 = lo + (hi - lo) * 0.618;
      (d2(m1) < d2(m2) ? hi : lo) = (d2(m1) < d2(m2) ? m2 : m1);
    }
    return std::sqrt(d2(0.5 * (lo + hi)));
  };
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-12, 12);
  double worst = 0;
  for (int i = 0; i < 300; ++i) {
    const Vec3 x(U(rng), U(rng), U(rng) - 10);
    const double e = exact(std::hypot(x.x(), x.y()), x.z());
    if (e > p.base_height_mm - x.z()) continue;  // base plane closer
    worst = std::max(worst, std::abs(dist(ph.to_world(x)) - e));
  }
  std::printf("max |mesh distance - exact| = %.4g mm\n", worst);
  EXPECT_LT(worst, 0.01);
}

// Label voxel counts converge to the analytic volumes as the voxels shrink. The phantom is
// placed obliquely: on an axis-aligned grid whose voxel centres fall exactly on the base plane, the
// centres on the plane count as inside and bias the count by half a voxel layer (a property of
// centre sampling, not of the phantom).
TEST(PhantomRender, LabelVolumesConverge) {
  Phantom ph(oblique_params());
  const double es = ph.es_time_ms();
  double prev_err[2] = {1e9, 1e9};
  for (double h : {2.0, 1.0, 0.5}) {
    const ImageGeometry g = phantom_default_geometry(ph, Vec3::Constant(h), 3);
    double ef_img = 0;
    for (int which = 0; which < 2; ++which) {
      const double t = which == 0 ? 0 : es;
      const Labels3 lab = render_phantom_labels(ph, g, t);
      std::size_t n[4] = {0, 0, 0, 0};
      for (std::size_t v = 0; v < lab.size(); ++v) ++n[lab[v]];
      const double vl = n[kPhantomLVBlood] * g.voxel_volume() / 1000, vr = n[kPhantomRVBlood] * g.voxel_volume() / 1000;
      const double el = std::abs(vl / ph.lv_volume_ml(t) - 1), er = std::abs(vr / ph.rv_volume_ml(t) - 1);
      std::printf("voxel %.2f mm t=%3.0f: LV %.3f mL (rel err %.2e), RV %.3f mL (rel err %.2e)\n", h, t, vl, el, vr, er);
      if (h == 0.5) {
        EXPECT_LT(el, 0.005);
        EXPECT_LT(er, 0.005);
      }
      if (which == 0) {
        EXPECT_LT(std::max(el, er), 2 * prev_err[0] + 1e-3) << "no convergence";
        prev_err[0] = std::max(el, er);
        ef_img = vl;
      } else {
        ef_img = 1 - vl / ef_img;
        std::printf("  voxel-count LV EF %.4f\n", ef_img);
        EXPECT_NEAR(ef_img, 0.60, h >= 2 ? 0.03 : 0.01);
      }
    }
  }
}

// Partial volume: the mean intensity of a supersampled labels-valued image equals the exact
// fraction volumes: with intensities (0 except LV blood = 1), sum * voxel volume -> LV volume.
TEST(PhantomRender, PartialVolumeIsAccurate) {
  Phantom ph(oblique_params());
  PhantomRenderParams rp = default_render_params(PhantomModality::mri);
  rp.psf_sigma_mm = 0;
  rp.snr = 0;
  rp.bias_amplitude = 0;
  rp.background = rp.lv_myocardium = rp.rv_myocardium = rp.rv_blood = 0;
  rp.lv_blood = 1;
  rp.supersampling = 4;
  const ImageGeometry g = phantom_default_geometry(ph, Vec3(1.5, 1.5, 4), 3);
  const Image3<float> img = render_phantom_image(ph, g, 0, rp);
  double sum = 0;
  for (std::size_t v = 0; v < img.size(); ++v) sum += img[v];
  const double vol = sum * g.voxel_volume() / 1000;
  std::printf("partial-volume LV %.3f mL vs %.3f mL\n", vol, ph.lv_edv_ml());
  EXPECT_NEAR(vol, ph.lv_edv_ml(), 0.005 * ph.lv_edv_ml());
}

TEST(PhantomRender, DeterministicNoiseAndMeasuredSnr) {
  Phantom ph;
  const ImageGeometry g = phantom_default_geometry(ph, Vec3(1.5, 1.5, 3), 5);
  PhantomRenderParams rp = default_render_params(PhantomModality::mri);
  rp.psf_sigma_mm = 0;
  rp.bias_amplitude = 0;
  rp.snr = 20;
  rp.seed = 42;
  const Image3<float> a = render_phantom_image(ph, g, 0, rp), b = render_phantom_image(ph, g, 0, rp);
  EXPECT_EQ(a.voxels(), b.voxels());
  rp.seed = 43;
  const Image3<float> c = render_phantom_image(ph, g, 0, rp);
  EXPECT_NE(a.voxels(), c.voxels());
  // SNR measured in LV blood voxels whose 26 neighbours are LV blood too (no partial volume).
  const Labels3 lab = render_phantom_labels(ph, g, 0);
  double s = 0, s2 = 0;
  std::size_t n = 0;
  for (int k = 1; k + 1 < g.dims.z(); ++k)
    for (int j = 1; j + 1 < g.dims.y(); ++j)
      for (int i = 1; i + 1 < g.dims.x(); ++i) {
        bool inner = true;
        for (int d = 0; d < 27 && inner; ++d)
          inner = lab(i + d % 3 - 1, j + (d / 3) % 3 - 1, k + d / 9 - 1) == kPhantomLVBlood;
        if (!inner) continue;
        s += a(i, j, k);
        s2 += a(i, j, k) * a(i, j, k);
        ++n;
      }
  const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  std::printf("measured SNR %.2f (requested 20) over %zu voxels, mean %.2f (blood %.0f)\n", rp.lv_blood / sd, n,
              mean, rp.lv_blood);
  EXPECT_GT(n, 5000u);
  EXPECT_NEAR(rp.lv_blood / sd, 20, 0.05 * 20);
  EXPECT_NEAR(mean, rp.lv_blood, 0.01 * rp.lv_blood);
}

TEST(PhantomRender, SpectContrastAndObliqueGrid) {
  Phantom ph;
  PhantomRenderParams rp = default_render_params(PhantomModality::spect);
  rp.snr = 0;
  // An oblique grid: rotated 30 degrees about z, 5 mm voxels.
  ImageGeometry g = phantom_default_geometry(ph, Vec3::Constant(5), 15);
  Mat3 rot = Eigen::AngleAxisd(kPi / 6, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 centre = g.index_to_world(0.5 * (g.dims.cast<double>() - Vec3::Ones()));
  g.affine.block<3, 3>(0, 0) = rot * g.affine.block<3, 3>(0, 0);
  g.affine.block<3, 1>(0, 3) = centre - g.affine.block<3, 3>(0, 0) * (0.5 * (g.dims.cast<double>() - Vec3::Ones()));
  const Image3<float> img = render_phantom_image(ph, g, 0, rp);
  auto at = [&](const Vec3& local) {
    const Vec3 ijk = g.world_to_index(ph.to_world(local));
    return img(static_cast<int>(std::lround(ijk.x())), static_cast<int>(std::lround(ijk.y())),
               static_cast<int>(std::lround(ijk.z())));
  };
  const PhantomParams& p = ph.params();
  const float lv_wall = at(Vec3(-(p.lv_endo_radius_mm + 5), 0, 0));
  const float lv_blood = at(Vec3(0, 0, 0));
  const float rv_wall = at(Vec3(p.rv_center_x_mm + p.rv_radius_x_mm + 2, 0, 0));
  std::printf("SPECT: LV wall %.1f, LV blood %.1f, RV wall %.1f\n", lv_wall, lv_blood, rv_wall);
  EXPECT_GT(lv_wall, 2 * lv_blood);
  EXPECT_GT(lv_wall, 1.5 * rv_wall);
}

TEST(PhantomRender, SequenceFrames) {
  Phantom ph;
  const ImageGeometry g = phantom_default_geometry(ph, Vec3::Constant(4), 5);
  PhantomRenderParams rp = default_render_params(PhantomModality::mri);
  const auto times = phantom_cycle_times(ph, 5);
  const Sequence4 seq = render_phantom_sequence(ph, g, times, rp);
  ASSERT_EQ(seq.size(), 5u);
  EXPECT_EQ(seq.times_ms[1], 200);
  EXPECT_NE(seq.frames[0].voxels(), seq.frames[1].voxels());
  EXPECT_THROW(render_phantom_sequence(ph, g, {10, 5}, rp), InputError);
}

// ---- make-phantom

TEST(MakePhantom, WritesImagesTruthAndSurfaces) {
  const auto dir = test::temp_dir();
  const auto r = test::run_tool("make-phantom", "--out '" + (dir / "out").string() +
                                                    "' --modality mri --spacing 3 3 6 --frames 4 --snr 15 --seed 5 "
                                                    "--surface-edge 3");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("EF 0.6"), std::string::npos) << r.output;
  // Independent readers: nibabel for the images, json and a plain OBJ parse in Python.
  const auto py = test::run_python(R"(
import json, nibabel as nib, numpy as np, os
d = ')" + (dir / "out").string() + R"('
t = json.load(open(os.path.join(d, 'truth.json')))
lab = nib.load(os.path.join(d, 'labels.nii.gz')); img = nib.load(os.path.join(d, 'image.nii.gz'))
L = np.asanyarray(lab.dataobj); I = np.asanyarray(img.dataobj)
assert L.shape[3] == 4 and I.shape == L.shape, (L.shape, I.shape)
vox = abs(np.linalg.det(lab.affine[:3, :3])) / 1000
for k, f in enumerate(t['frames']):
    lv = (L[..., k] == 2).sum() * vox
    assert abs(lv / f['lv_volume_ml'] - 1) < 0.08, (k, lv, f['lv_volume_ml'])
    v = [l.split()[1:] for l in open(os.path.join(d, f['surfaces']['lv_cavity'])) if l.startswith('v ')]
    F = np.array([l.split()[1:] for l in open(os.path.join(d, f['surfaces']['lv_cavity'])) if l.startswith('f ')], int) - 1
    V = np.array(v, float)
    vol = np.einsum('ij,ij->i', V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6000
    assert abs(vol / f['lv_volume_ml'] - 1) < 0.02, (vol, f['lv_volume_ml'])
s = t['summary']
assert abs(s['lv_ef'] - 0.6) < 1e-12 and s['ed_frame'] == 0 and s['es_frame'] == 2, s
assert I[..., 0].mean() > 10
print('ok')
)");
  EXPECT_EQ(py.status, 0) << py.output;
  EXPECT_NE(py.output.find("ok"), std::string::npos) << py.output;
}

TEST(MakePhantom, BadParametersExitTwoWithoutOutput) {
  const auto dir = test::temp_dir();
  const auto pj = dir / "p.json";
  std::ofstream(pj) << R"({"lv_ef": 0.6, "lv_wall_thickness": 10})";
  auto r = test::run_tool("make-phantom", "--out '" + (dir / "o1").string() + "' --params '" + pj.string() + "' --static");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("lv_wall_thickness"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("p.json"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "o1" / "truth.json"));
  std::ofstream(pj) << R"({"lv_ef": 0.95})";
  r = test::run_tool("make-phantom", "--out '" + (dir / "o2").string() + "' --params '" + pj.string() + "' --static");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("lv_ef"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "o2" / "labels.nii.gz"));
  std::ofstream(pj) << "{not json";
  r = test::run_tool("make-phantom", "--out '" + (dir / "o3").string() + "' --params '" + pj.string() + "' --static");
  EXPECT_EQ(r.status, 2) << r.output;
  r = test::run_tool("make-phantom", "--out '" + (dir / "o4").string() + "' --spacing 1 0 1 --static");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("spacing"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "o4" / "labels.nii.gz"));
}

}  // namespace
}  // namespace proheart
