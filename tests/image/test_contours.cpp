// Expert contours (lib/image/contours.h) and the contours-to-labels tool on the real Sunnybrook
// case SCD0000301: the contours land on the images they name (slice and phase from the DICOM
// headers, checked against the README's file layout and the NIfTI's affine), their label maps
// equal the case's label maps (nifti/*_gt.nii.gz, rasterised independently from the same files)
// in world space, and the volumes are the README's reference. Bad contour files and folders are
// refused by name.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "dicom_test_support.h"
#include "image/contours.h"
#include "image/image_io.h"
#include "test_image_io_support.h"
#include "test_support.h"

namespace proheart {
namespace fs = std::filesystem;

namespace {

const fs::path& kCase = test::sunnybrook_case();

/// Dice of label `v` between `a` and the voxels of `b` at the same world points.
struct Agreement {
  double dice_cavity = 0, dice_myocardium = 0;
  std::size_t differing = 0, off_grid = 0;
};

template <class T, class U>
Agreement agreement(const Image3<T>& a, const Image3<U>& b) {
  Agreement g;
  const Mat4 to_b = b.affine().inverse() * a.affine();
  std::map<int, std::size_t> both, in_a, in_b;
  for (int k = 0; k < a.nz(); ++k)
    for (int j = 0; j < a.ny(); ++j)
      for (int i = 0; i < a.nx(); ++i) {
        const Vec3 u = (to_b * Eigen::Vector4d(i, j, k, 1)).head<3>();
        const Vec3i v = u.array().round().cast<int>();
        if ((u - v.cast<double>()).cwiseAbs().maxCoeff() > 1e-3 || !b.inside(v.x(), v.y(), v.z())) {
          ++g.off_grid;
          continue;
        }
        const int la = static_cast<int>(a(i, j, k)), lb = static_cast<int>(b(v.x(), v.y(), v.z()));
        ++in_a[la];
        ++in_b[lb];
        if (la == lb) ++both[la];
        else ++g.differing;
      }
  auto dice = [&](int l) { return in_a[l] + in_b[l] ? 2.0 * both[l] / (in_a[l] + in_b[l]) : 1.0; };
  g.dice_cavity = dice(1);
  g.dice_myocardium = dice(2);
  return g;
}

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

}  // namespace

TEST(Contours, ParsesPointsAndRefusesGarbage) {
  const auto pts = parse_contour_points("112.00 115.00\n112.50\t114.50\r\n\n113 114\n+1e2 -3.5\n", "c.txt");
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_EQ(pts[0], Eigen::Vector2d(112, 115));
  EXPECT_EQ(pts[1], Eigen::Vector2d(112.5, 114.5));
  EXPECT_EQ(pts[3], Eigen::Vector2d(100, -3.5));
  struct Case {
    std::string text, field;
  };
  for (const Case& c : {Case{"", "points"}, Case{"\n\n  \n", "points"}, Case{"1 2\n3 4\n", "points"},
                        Case{"1 1\n2 2\n3 3\n", "points"},  // collinear: no area
                        Case{"1 2\n3 4\nfive 6\n", "line 3"}, Case{"1 2\n3 4 5\n6 7\n", "line 2"},
                        Case{"1 2\n3\n6 7\n", "line 2"}, Case{"1 2\n3 4\n5 nan\n", "line 3"},
                        Case{"1 2\n3 4\n5 inf\n", "line 3"}, Case{"1 2\n1e999 4\n5 6\n", "line 2"},
                        Case{"1,2\n3,4\n5,6\n", "line 1"}, Case{"1 2\n3 4x\n5 6\n", "line 2"},
                        Case{std::string("1 2\n3 4\n5\0 6\n", 13), "line 3"}}) {
    const auto e = test::input_error([&] { (void)parse_contour_points(c.text, "c.txt"); }, c.text);
    EXPECT_EQ(e.file(), "c.txt") << e.what();
    EXPECT_EQ(e.field(), c.field) << c.text << " -> " << e.what();
  }
  const auto dir = test::temp_dir();
  test::expect_input_error([&] { (void)read_contour_points(dir / "none.txt"); }, dir / "none.txt", "file");
  write_file(dir / "empty.txt", "");
  test::expect_input_error([&] { (void)read_contour_points(dir / "empty.txt"); }, dir / "empty.txt", "points");
}

TEST(Contours, RasterisedPixelsByCentre) {
  // A 2 x 2 square with corners on pixel centres, in both orientations: its inside and bottom
  // edge (larger y) count, its top edge (smaller y) does not; the left and right edges count.
  for (bool reversed : {false, true}) {
    std::vector<Eigen::Vector2d> sq = {{1, 1}, {3, 1}, {3, 3}, {1, 3}};
    if (reversed) std::reverse(sq.begin(), sq.end());
    const auto m = rasterise_polygon(sq, 5, 5);
    auto at = [&](int i, int j) { return int(m[static_cast<std::size_t>(i + 5 * j)]); };
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) {
        const bool want = i >= 1 && i <= 3 && j >= 2 && j <= 3;
        EXPECT_EQ(at(i, j), want ? 1 : 0) << i << "," << j << (reversed ? " reversed" : "");
      }
  }
  // A diamond: the slanted edges' centres count, the top vertex does not, the bottom one does.
  const auto d = rasterise_polygon({{2, 0}, {4, 2}, {2, 4}, {0, 2}}, 5, 5);
  auto dat = [&](int i, int j) { return int(d[static_cast<std::size_t>(i + 5 * j)]); };
  EXPECT_EQ(dat(2, 0), 0);
  EXPECT_EQ(dat(2, 4), 1);
  EXPECT_EQ(dat(0, 2), 1);
  EXPECT_EQ(dat(4, 2), 1);
  EXPECT_EQ(dat(1, 1), 1);
  EXPECT_EQ(dat(3, 3), 1);
  EXPECT_EQ(dat(0, 0), 0);
  // A polygon partly off the slice is clipped.
  const auto c = rasterise_polygon({{-10, -10}, {2, -10}, {2, 2}, {-10, 2}}, 4, 4);
  EXPECT_EQ(std::count(c.begin(), c.end(), 1), 9);  // i 0..2, j 0..2 (the bottom edge y = 2 counts)
}

TEST(Contours, SunnybrookContoursOnTheirImages) {
  if (!fs::exists(kCase / "contours")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const DicomSeriesInfo series = read_dicom_series_info(kCase / "dicom");
  const auto contours = read_sunnybrook_contours(series, kCase / "contours");
  ASSERT_EQ(contours.size(), 30u);  // 10 endo at ED and ES, 10 epi at ED
  const Sequence4 nii = read_sequence(kCase / "nifti" / "SCD0000301_4d.nii.gz");
  double world_err = 0;
  std::map<std::pair<int, int>, int> per_phase_kind;
  for (const auto& c : contours) {
    const int n = c.image_number;
    // The image: DICOM file n (InstanceNumber n); README: NIfTI slice (n-1)/20, phase (n-1)%20,
    // so DICOM slice 9 - (n-1)/20.
    EXPECT_EQ(c.image.filename().string(), std::to_string(n) + ".dcm");
    EXPECT_EQ(c.phase, (n - 1) % 20) << c.file;
    EXPECT_EQ(c.slice, 9 - (n - 1) / 20) << c.file;
    ++per_phase_kind[{c.phase, static_cast<int>(c.kind)}];
    // The file's points, in order, and the same points in world space through the NIfTI's own
    // affine (its slice index (n-1)/20).
    const auto pts = read_contour_points(c.file);
    ASSERT_EQ(c.pixels, pts);
    ASSERT_EQ(c.world.size(), pts.size());
    for (std::size_t p = 0; p < pts.size(); ++p)
      world_err = std::max(world_err, (c.world[p] - nii.frames[0].index_to_world(Vec3(pts[p].x(), pts[p].y(), (n - 1) / 20)))
                                          .norm());
  }
  EXPECT_LE(world_err, 1e-3);
  EXPECT_EQ(per_phase_kind.at({19, 0}), 10);
  EXPECT_EQ(per_phase_kind.at({19, 1}), 10);
  EXPECT_EQ(per_phase_kind.at({6, 0}), 10);
  EXPECT_EQ(per_phase_kind.size(), 3u);
  // The same from the folder.
  EXPECT_EQ(read_sunnybrook_contours(kCase / "dicom", kCase / "contours").size(), 30u);

  // Label maps against the case's, in world space, and the README's volumes.
  const auto phases = contoured_phases(series, contours);
  ASSERT_EQ(phases.size(), 2u);
  struct Ref {
    int phase;
    const char* gt;
    double cavity_ml, myocardium_ml;
  };
  for (const Ref& r : {Ref{6, "SCD0000301_frame07_gt.nii.gz", 182.5, 0.0}, Ref{19, "SCD0000301_frame20_gt.nii.gz", 232.7, 126.6}}) {
    const ContouredPhase& p = phases[r.phase == 6 ? 0 : 1];
    ASSERT_EQ(p.phase, r.phase);
    const Labels3 gt = read_image<std::int32_t>(kCase / "nifti" / r.gt);
    const Agreement g = agreement(p.labels, gt);
    EXPECT_EQ(g.off_grid, 0u);
    EXPECT_GE(g.dice_cavity, 0.99);
    EXPECT_GE(g.dice_myocardium, 0.99);
    EXPECT_NEAR(p.cavity_ml, r.cavity_ml, 0.01 * r.cavity_ml);
    EXPECT_NEAR(p.myocardium_ml, r.myocardium_ml, 0.01 * r.myocardium_ml + 1e-9);
    EXPECT_EQ(p.endo_slices, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
    EXPECT_EQ(p.epi_slices.size(), r.phase == 19 ? 10u : 0u);
    EXPECT_DOUBLE_EQ(p.time_ms, series.times_ms[static_cast<std::size_t>(r.phase)]);
    // Contours shifted by half a pixel (the other common pixel-centre convention) do not agree.
    auto shifted = contours;
    for (auto& c : shifted)
      for (auto& q : c.pixels) q += Eigen::Vector2d(0.5, 0.5);
    const Agreement s = agreement(rasterise_contours(series.geometry, shifted, r.phase), gt);
    std::cout << "Sunnybrook phase " << r.phase << ": cavity " << p.cavity_ml << " mL (README " << r.cavity_ml
              << "), myocardium " << p.myocardium_ml << " mL (README " << r.myocardium_ml << "); vs " << r.gt
              << ": Dice cavity " << g.dice_cavity << ", myocardium " << g.dice_myocardium << ", " << g.differing
              << " differing voxels of " << p.labels.size() << "; shifted by half a pixel: " << s.differing
              << " differing\n";
    EXPECT_GT(s.differing, 100u);
  }
}

TEST(Contours, BadContourFoldersRefusedByName) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const DicomSeriesInfo series = read_dicom_series_info(kCase / "dicom");
  const auto dir = test::temp_dir();
  const std::string good = "100 100\n110 100\n110 110\n100 110\n";
  // No contour file at all (a stray file is skipped with a warning).
  write_file(dir / "none" / "notes.txt", "nothing here");
  test::expect_input_error([&] { (void)read_sunnybrook_contours(series, dir / "none"); }, dir / "none", "folder");
  test::expect_input_error([&] { (void)read_sunnybrook_contours(series, dir / "missing"); }, dir / "missing", "folder");
  struct Case {
    std::string name, text, field;
  };
  for (const Case& c : {Case{"IM-0001-0020-icontour-manual.txt", "", "points"},
                        Case{"IM-0001-0020-icontour-manual.txt", "100 100\n110 100\n", "points"},
                        Case{"IM-0001-0020-ocontour-manual.txt", "100 100\n110 x\n110 110\n", "line 2"},
                        Case{"IM-0001-0999-icontour-manual.txt", good, "image number"},
                        Case{"IM-0001-0000-icontour-manual.txt", good, "image number"},
                        Case{"IM-0001-0020-icontour-manual.txt", "100 100\n300 100\n110 110\n", "line 2"},
                        Case{"IM-0001-0020-icontour-manual.txt", "100 100\n110 100\n110 -0.6\n", "line 3"}}) {
    const auto d = dir / "case";
    fs::remove_all(d);
    write_file(d / "i-contours" / c.name, c.text);
    write_file(d / "i-contours" / "IM-0001-0040-icontour-manual.txt", good);
    test::expect_input_error([&] { (void)read_sunnybrook_contours(series, d); }, d / "i-contours" / c.name, c.field);
  }
  // Two endocardial contours of one image.
  write_file(dir / "twice" / "a" / "IM-0001-0020-icontour-manual.txt", good);
  write_file(dir / "twice" / "b" / "IM-0001-0020-icontour-expert2.txt", good);
  test::expect_input_error([&] { (void)read_sunnybrook_contours(series, dir / "twice"); },
                           dir / "twice" / "b" / "IM-0001-0020-icontour-expert2.txt", "image number");
  // Papillary contours and other files are skipped; the image numbers are InstanceNumbers.
  write_file(dir / "skip" / "IM-0001-0020-p1contour-manual.txt", good);
  write_file(dir / "skip" / "IM-0001-0020-icontour-manual.txt", good);
  write_file(dir / "skip" / "README", "contours by expert 1");
  const auto ok = read_sunnybrook_contours(series, dir / "skip");
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].kind, ContourKind::endo);
  EXPECT_EQ(ok[0].phase, 19);
  EXPECT_EQ(ok[0].slice, 9);
}

TEST(ContoursToLabelsTool, SunnybrookLabelsAndVolumes) {
  if (!fs::exists(kCase / "contours")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir();
  const auto r = test::run_tool("contours-to-labels", "'" + (kCase / "dicom").string() + "' '" +
                                                          (kCase / "contours").string() + "' -o '" +
                                                          (dir / "out").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  std::cout << r.output;
  nlohmann::json j;
  std::ifstream(dir / "out" / "contours.json") >> j;
  ASSERT_EQ(j["phases"].size(), 2u);
  const Sequence4 seq = read_dicom_series(kCase / "dicom");
  struct Ref {
    const char* gt;
    double cavity_ml, myocardium_ml;
  };
  const std::map<int, Ref> refs = {{6, {"SCD0000301_frame07_gt.nii.gz", 182.5, 0.0}},
                                   {19, {"SCD0000301_frame20_gt.nii.gz", 232.7, 126.6}}};
  for (const auto& p : j["phases"]) {
    const int phase = p["phase"];
    const Ref& ref = refs.at(phase);
    const fs::path file = dir / "out" / p["file"].get<std::string>();
    const Labels3 labels = read_image<std::int32_t>(file);
    ASSERT_TRUE(labels.geometry().same_grid(seq.frames[0].geometry(), 1e-4));
    const Agreement g = agreement(labels, read_image<std::int32_t>(kCase / "nifti" / ref.gt));
    EXPECT_EQ(g.off_grid, 0u);
    EXPECT_GE(g.dice_cavity, 0.99);
    EXPECT_GE(g.dice_myocardium, 0.99);
    EXPECT_NEAR(p["cavity_ml"].get<double>(), ref.cavity_ml, 0.01 * ref.cavity_ml);
    EXPECT_NEAR(p["myocardium_ml"].get<double>(), ref.myocardium_ml, 0.01 * ref.myocardium_ml + 1e-9);
    EXPECT_DOUBLE_EQ(p["trigger_time_ms"].get<double>(), seq.times_ms[static_cast<std::size_t>(phase)]);
    EXPECT_EQ(p["endo_slices"].size(), 10u);
    // The volumes as nibabel reads the file: voxel count x |det| of the affine.
    const auto py = test::run_python("import nibabel as nib, numpy as np\n"
                                     "img = nib.load(r'" + file.string() + "')\n"
                                     "a = np.asanyarray(img.dataobj); v = abs(np.linalg.det(img.affine[:3,:3])) / 1000\n"
                                     "print('%.6f %.6f' % ((a == 1).sum() * v, (a == 2).sum() * v))\n");
    ASSERT_EQ(py.status, 0) << py.output;
    double cav = 0, myo = 0;
    std::istringstream(py.output) >> cav >> myo;
    EXPECT_NEAR(p["cavity_ml"].get<double>(), cav, 1e-3);
    EXPECT_NEAR(p["myocardium_ml"].get<double>(), myo, 1e-3);
  }
  EXPECT_EQ(j["contours"].size(), 30u);
}

TEST(ContoursToLabelsTool, BadInputExitTwoWithoutOutput) {
  if (!fs::exists(kCase / "dicom")) GTEST_SKIP() << "no Sunnybrook data at " << kCase;
  const auto dir = test::temp_dir();
  const std::string good = "100 100\n110 100\n110 110\n100 110\n";
  write_file(dir / "garbage" / "IM-0001-0020-icontour-manual.txt", "100 100\n110 100\nEOF\n");
  write_file(dir / "empty" / "IM-0001-0020-icontour-manual.txt", "");
  write_file(dir / "unknown" / "IM-0001-0201-icontour-manual.txt", good);
  write_file(dir / "good" / "IM-0001-0020-icontour-manual.txt", good);
  // A folder mixing two series.
  for (int s = 0; s < 10; ++s) {
    fs::create_directories(dir / "two-series");
    fs::copy_file(test::sunnybrook_dicom(s * 20 + 20), dir / "two-series" / (std::to_string(s * 20 + 20) + ".dcm"));
  }
  test::edit_dicom(test::sunnybrook_dicom(7), dir / "two-series" / "other.dcm", [](gdcm::DataSet& ds) {
    test::set_text(ds, 0x0020, 0x000e, gdcm::VR::UI, "1.2.3.4.5");
  });
  const std::string dicom = "'" + (kCase / "dicom").string() + "' ";
  const fs::path out = dir / "out";
  const std::string o = " -o '" + out.string() + "'";
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {Case{dicom + "'" + (dir / "garbage").string() + "'" + o, "line 3"},
                        Case{dicom + "'" + (dir / "empty").string() + "'" + o, "points"},
                        Case{dicom + "'" + (dir / "unknown").string() + "'" + o, "image 201"},
                        Case{dicom + "'" + (dir / "nowhere").string() + "'" + o, "nowhere"},
                        Case{"'" + (dir / "two-series").string() + "' '" + (dir / "good").string() + "'" + o, "2 series"},
                        Case{dicom + "'" + (dir / "good").string() + "' -o '" + (dir / "good").string() + "'", "--out"},
                        Case{dicom + "'" + (dir / "good").string() + "'", "--out"}}) {
    const auto r = test::run_tool("contours-to-labels", c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  EXPECT_EQ(test::files_in(dir / "good"), 1u);  // nothing written beside the input
  const auto v = test::run_tool("contours-to-labels", "--version");
  EXPECT_EQ(v.status, 0);
  EXPECT_NE(v.output.find("contours-to-labels (proheart "), std::string::npos) << v.output;
}

}  // namespace proheart
