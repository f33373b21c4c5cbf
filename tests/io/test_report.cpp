#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../analysis/synthetic_lv.h"
#include "core/error.h"
#include "io/report.h"
#include "test_support.h"

namespace proheart {
namespace {

TEST(Report, CsvAndJsonReadBackByPython) {
  const auto dir = test::temp_dir();
  write_csv({{"time_ms", "v_ml"}, {{0, 10, 20}, {1.5, NAN, 1e-7}}}, dir / "a.csv");
  write_json_file({{"ef_percent", 55.5}, {"name", "x<y"}}, dir / "a.json");
  const auto r = test::run_python(R"(
import csv, json
rows = list(csv.reader(open(')" + (dir / "a.csv").string() + R"(')))
print(rows)
assert rows[0] == ['time_ms', 'v_ml']
assert [float(x) for x in (rows[1][0], rows[2][0], rows[3][0])] == [0, 10, 20]
assert float(rows[1][1]) == 1.5 and rows[2][1] == '' and abs(float(rows[3][1]) - 1e-7) < 1e-20
j = json.load(open(')" + (dir / "a.json").string() + R"('))
assert j['ef_percent'] == 55.5 and j['name'] == 'x<y'
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THROW(write_csv({{"a"}, {{1}, {2}}}, dir / "b.csv"), InputError);
  EXPECT_THROW(write_csv({{"a", "b"}, {{1}, {2, 3}}}, dir / "b.csv"), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "b.csv"));
}

TEST(Report, HtmlParsedByPython) {
  const auto dir = test::temp_dir();
  HtmlReport h;
  h.title = "T & <b>";
  h.rows = {{"LV EF", "55.00", "%", "60.00", "-5.00"}, {"EDV", "120", "ml", "", ""}};
  h.figures = {{"v.png", "Volumes"}, {"r.png", "Rotation"}};
  h.notes = {"a note"};
  write_html_report(h, dir / "r.html");
  const auto r = test::run_python(R"(
from html.parser import HTMLParser
class P(HTMLParser):
    def __init__(s):
        super().__init__(); s.imgs = []; s.cells = []; s.title = ''; s.intitle = False; s.incell = False
    def handle_starttag(s, t, a):
        if t == 'img': s.imgs.append(dict(a)['src'])
        if t == 'title': s.intitle = True
        if t in ('td', 'th'): s.incell = True; s.cells.append('')
    def handle_endtag(s, t):
        if t == 'title': s.intitle = False
        if t in ('td', 'th'): s.incell = False
    def handle_data(s, d):
        if s.intitle: s.title += d
        if s.incell: s.cells[-1] += d
p = P(); p.feed(open(')" + (dir / "r.html").string() + R"(').read())
assert p.imgs == ['v.png', 'r.png'], p.imgs
assert p.title == 'T & <b>', p.title
assert 'Truth' in p.cells and '60.00' in p.cells and '-5.00' in p.cells, p.cells
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
}

// The whole heart report on the synthetic LV with a prescribed motion, and its comparison with
// a truth JSON in the phantom's format built from the same prescribed motion.
struct Prescribed {
  test::ShellSpec s;
  double c = 0.15, phi_base = -4, phi_apex = 11;
  std::vector<double> f = {0, 0.4, 0.9, 1.0, 0.5, 0.1};
};

HeartMotion prescribed_motion(const Prescribed& p, const test::SyntheticLV& lv) {
  HeartMotion h;
  h.mesh = lv.mesh;
  h.aha = lv.aha;
  h.surfaces = lv.surfaces;
  const double L = p.s.z_cut + p.s.c_in;
  for (std::size_t k = 0; k < p.f.size(); ++k) {
    h.times_ms.push_back(80.0 * static_cast<double>(k));
    Points U(lv.mesh.points.rows(), 3);
    for (Eigen::Index i = 0; i < U.rows(); ++i) {
      const Vec3 X = lv.mesh.points.row(i).transpose();
      const double xi = (p.s.z_cut - X.z()) / L;
      const double phi = p.f[k] * (p.phi_base + (p.phi_apex - p.phi_base) * xi);
      const Vec3 q = test::rotation(Vec3(0, 0, -1), phi) * Vec3(X.x() * (1 - p.c * p.f[k]), X.y() * (1 - p.c * p.f[k]), X.z());
      U.row(i) = (q - X).transpose();
    }
    h.displacements.push_back(U);
  }
  return h;
}

nlohmann::json prescribed_truth(const Prescribed& p, const HeartMotion& h) {
  // Phantom-format truth: local frame = world, long axis (apex -> base) +z, levels at the base
  // plane, z = 0 and the endocardial apex; rotation linear in z; volumes (1 - c f)^2 V0.
  const double v0 = test::truncated_spheroid_volume(p.s.a_in, p.s.c_in, p.s.z_cut) / 1000;
  const double L = p.s.z_cut + p.s.c_in;
  auto rot = [&](double z, double f) { return f * (p.phi_base + (p.phi_apex - p.phi_base) * (p.s.z_cut - z) / L); };
  nlohmann::json j;
  j["geometry"] = {{"center_mm", {0, 0, 0}},
                   {"long_axis", {0, 0, 1}},
                   {"levels_ed_local_z_mm", {{"apex", -p.s.c_in}, {"equator", 0.0}, {"base", p.s.z_cut}}}};
  for (std::size_t k = 0; k < h.times_ms.size(); ++k) {
    const double f = p.f[k], s = 1 - p.c * f;
    j["frames"].push_back({{"time_ms", h.times_ms[k]},
                           {"lv_volume_ml", s * s * v0},
                           {"rotation_deg", {{"base", rot(p.s.z_cut, f)}, {"equator", rot(0, f)}, {"apex", rot(-p.s.c_in, f)}}}});
  }
  return j;
}

TEST(HeartReport, WritesEverythingAndComparesWithTruth) {
  const auto dir = test::temp_dir();
  Prescribed p;
  const test::SyntheticLV lv = test::make_shell(p.s);
  const HeartMotion h = prescribed_motion(p, lv);
  const MotionAnalysis a = analyse_motion(h);
  const nlohmann::json truth = prescribed_truth(p, h);
  HeartReportOptions o;
  o.truth = &truth;
  o.truth_file = "truth.json";
  o.inputs = {{"model", "synthetic"}};
  const nlohmann::json j = write_heart_report(a, dir, o);
  for (const char* f : {"report.json", "report.html", "volumes.csv", "rotation.csv", "radial.csv", "thickness.csv",
                        "strain.csv", "volumes.png", "rotation.png", "radial.png", "thickness.png", "strain.png",
                        "strain_segments.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  // EF: the truth is the smooth motion's; the twist (volume-preserving for the smooth cavity)
  // changes the volume of the coarse polyhedron a little (a discretisation error: EF is exact
  // for the radial scaling alone, see test_motion_analysis), so within 0.2 points here;
  // EDV within the polyhedral discretisation (< 2 %); rotations at the levels and the twist
  // exact (rotation linear in z).
  const auto& tc = j["truth_comparison"];
  const double s = 1 - p.c;
  EXPECT_NEAR(tc["lv_ef_percent"]["truth"].get<double>(), 100 * (1 - s * s), 1e-9);
  EXPECT_NEAR(tc["lv_ef_percent"]["error"].get<double>(), 0, 0.2);
  EXPECT_LT(std::abs(tc["lv_edv_ml"]["error"].get<double>()), 0.02 * tc["lv_edv_ml"]["truth"].get<double>());
  for (const char* l : {"base", "equator", "apex"})
    EXPECT_NEAR(tc[std::string("rotation_es_") + l + "_deg"]["error"].get<double>(), 0, 1e-9) << l;
  EXPECT_NEAR(tc["peak_twist_deg"]["error"].get<double>(), 0, 1e-9);
  EXPECT_GT(tc["peak_twist_deg"]["truth"].get<double>(), 5);
  // Independent read-back: CSV columns match report.json; the HTML shows every PNG that exists.
  const auto r = test::run_python(R"(
import csv, json, os
from html.parser import HTMLParser
d = ')" + dir.string() + R"('
j = json.load(open(os.path.join(d, 'report.json')))
rows = list(csv.DictReader(open(os.path.join(d, 'volumes.csv'))))
assert len(rows) == len(j['times_ms'])
for r, v in zip(rows, j['lv']['volume_ml']):
    assert abs(float(r['lv_volume_ml']) - v) < 1e-8 * v
rot = list(csv.DictReader(open(os.path.join(d, 'rotation.csv'))))
tw = j['motion']['epi']['twist_deg']
for r, v in zip(rot, tw):
    assert abs(float(r['epi_twist_deg']) - v) < 1e-8 * max(1, abs(v))
class P(HTMLParser):
    imgs = []
    def handle_starttag(s, t, a):
        if t == 'img': s.imgs.append(dict(a)['src'])
p = P(); p.feed(open(os.path.join(d, 'report.html')).read())
pngs = sorted(f for f in os.listdir(d) if f.endswith('.png'))
assert sorted(p.imgs) == pngs, (p.imgs, pngs)
assert 'counter-clockwise seen from the apex' in j['conventions']['rotation']
print('ok')
)");
  EXPECT_EQ(r.status, 0) << r.output;
  // A truth without frames at the series' times is an InputError naming the truth file.
  nlohmann::json bad = truth;
  bad["frames"][2]["time_ms"] = 1234.5;
  try {
    compare_with_phantom_truth(a, bad, "truth.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "truth.json");
    EXPECT_EQ(e.field(), "frames");
  }
  bad = truth;
  bad.erase("geometry");
  EXPECT_THROW(compare_with_phantom_truth(a, bad, "truth.json"), InputError);
}

}  // namespace
}  // namespace proheart

#include "phantom/phantom.h"
#include "phantom/phantom_truth.h"

namespace proheart {
namespace {

// The analytic phantom's exact motion applied to a tet mesh of its LV wall (the concentric
// endo/epi spheroids of the default phantom, cut at its base plane): EF within 1 point and
// peak twist within 1 degree of the phantom's truth, base clockwise and apex counter-clockwise.
TEST(HeartReport, PhantomLVMotionAgainstTruth) {
  const Phantom ph;
  const PhantomParams& pp = ph.params();
  test::ShellSpec s;
  s.a_in = pp.lv_endo_radius_mm, s.c_in = pp.lv_endo_half_length_mm;
  s.a_out = s.a_in + pp.lv_wall_mm, s.c_out = s.c_in + pp.lv_apex_wall_mm;
  s.z_cut = pp.base_height_mm;
  s.n_theta = 48, s.n_v = 24, s.n_layers = 3;
  const test::SyntheticLV lv = test::make_shell(s);
  HeartMotion h;
  h.mesh = lv.mesh;
  h.aha = lv.aha;
  h.surfaces = lv.surfaces;
  for (int k = 0; k < 10; ++k) h.times_ms.push_back(pp.period_ms * k / 10.0);
  h.times_ms[4] = ph.es_time_ms();  // sample ES exactly
  for (double t : h.times_ms) {
    Points U(lv.mesh.points.rows(), 3);
    for (Eigen::Index i = 0; i < U.rows(); ++i) {
      const Vec3 X = ph.to_world(lv.mesh.points.row(i).transpose());
      U.row(i) = (ph.forward(X, t) - X).transpose();
    }
    h.displacements.push_back(U);
  }
  for (Eigen::Index i = 0; i < h.mesh.points.rows(); ++i)
    h.mesh.points.row(i) = ph.to_world(lv.mesh.points.row(i).transpose()).transpose();
  const MotionAnalysis a = analyse_motion(h);
  const nlohmann::json truth = phantom_truth_json(ph, h.times_ms);
  const TruthComparison tc = compare_with_phantom_truth(a, truth, "truth.json");
  EXPECT_EQ(a.es_frame, 4);
  EXPECT_NEAR(tc.json["lv_ef_percent"]["truth"].get<double>(), 100 * pp.lv_ef, 1e-9);
  EXPECT_LT(std::abs(tc.json["lv_ef_percent"]["error"].get<double>()), 1.0);
  EXPECT_LT(std::abs(tc.json["peak_twist_deg"]["error"].get<double>()), 1.0);
  EXPECT_LT(a.level_curves("epi")->rotation_deg[0][4], 0);
  EXPECT_GT(a.level_curves("epi")->rotation_deg[2][4], 0);
  std::cout << "phantom LV: EF " << a.lv.ef_percent << " % (truth " << 100 * pp.lv_ef << "), peak twist "
            << a.level_curves("epi")->peak_twist.value << " deg (truth at the same levels "
            << tc.json["peak_twist_deg"]["truth"].get<double>() << ")\n";
  // And the report of it, for a look at the plots.
  const auto dir = test::temp_dir();
  HeartReportOptions o;
  o.truth = &truth;
  o.truth_file = "truth.json";
  write_heart_report(a, dir, o);
}

}  // namespace
}  // namespace proheart
