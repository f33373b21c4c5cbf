// The image-threshold and image-morphology tools: outputs read back (by our reader and by
// nibabel) and checked against the library on the same input; bad options give exit 2 and no
// output file. The tools that take a 3D image take one frame (--frame) of a 4D file or of a DICOM
// folder (the real Sunnybrook case).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

#include "image/components.h"
#include "image/image_io.h"
#include "image/morphology.h"
#include "image/threshold.h"
#include "dicom_test_support.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

Mat4 oblique(const Vec3& spacing) {
  Mat4 A = Mat4::Identity();
  A.block<3, 3>(0, 0) = Eigen::AngleAxisd(0.3, Vec3(0, 0, 1)).toRotationMatrix() * spacing.asDiagonal();
  A.block<3, 1>(0, 3) = Vec3(-20, 15, -8);
  return A;
}

/// A bright noisy ball with a dark cavity and a small bright speck apart from it.
Image3<float> test_image() {
  const Vec3i dims(32, 28, 20);
  Image3<float> img(ImageGeometry{dims, oblique(Vec3(1.0, 1.1, 1.6))}, 0.0f);
  std::mt19937 rng(8);
  std::normal_distribution<float> noise(0.0f, 8.0f);
  for (int k = 0; k < dims.z(); ++k)
    for (int j = 0; j < dims.y(); ++j)
      for (int i = 0; i < dims.x(); ++i) {
        const double r = Vec3((i - 15) * 1.0, (j - 14) * 1.1, (k - 10) * 1.6).norm();
        float v = 40.0f;
        if (r < 11 && r > 4) v = 160.0f;
        if (i >= 29 && j <= 2 && k <= 1) v = 160.0f;  // the speck
        img(i, j, k) = v + noise(rng);
      }
  return img;
}

/// "count checksum" of the nonzero voxels of a mask: their number and the sum of their linear
/// indices (x fastest), as nibabel sees the file.
std::string nibabel_summary(const fs::path& file) {
  const auto r = test::run_python(
      "import nibabel as nib, numpy as np\n"
      "img = nib.load(r'" + file.string() + "')\n"
      "a = np.asanyarray(img.dataobj)\n"
      "nz = np.argwhere(a != 0)\n"
      "sh = a.shape\n"
      "lin = nz[:,0] + sh[0] * (nz[:,1] + sh[1] * nz[:,2])\n"
      "print(a.dtype, sh[0], sh[1], sh[2], len(nz), int(lin.sum()), sorted(set(np.unique(a).tolist())))\n"
      "print(' '.join('%.6f' % v for v in img.affine[:3].ravel()))\n");
  EXPECT_EQ(r.status, 0) << r.output;
  return r.output;
}

std::string our_summary(const Mask3& m) {
  std::size_t count = 0;
  long long lin = 0;
  for (std::size_t n = 0; n < m.size(); ++n)
    if (m[n]) ++count, lin += static_cast<long long>(n);
  std::ostringstream os;
  os << "uint8 " << m.nx() << " " << m.ny() << " " << m.nz() << " " << count << " " << lin << " "
     << (count == m.size() ? "[1]" : count == 0 ? "[0]" : "[0, 1]") << "\n";
  char buf[64];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, "%.6f", m.affine()(r, c));
      os << buf << (r == 2 && c == 3 ? "\n" : " ");
    }
  return os.str();
}

TEST(ImageThresholdTool, OtsuKeepLargestFillHoles) {
  const fs::path dir = test::temp_dir();
  const Image3<float> img = test_image();
  write_image(img, dir / "in.nii.gz");
  const auto r = test::run_tool("image-threshold",
                                "'" + (dir / "in.nii.gz").string() + "' -o '" + (dir / "mask.nii.gz").string() +
                                    "' --otsu --fill-holes");  // keep-largest and 6-connected: the defaults
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("otsu threshold"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("largest of"), std::string::npos) << r.output;
  // The library on the same input (as the tool reads it).
  const Image3<double> in = read_image<double>(dir / "in.nii.gz");
  const OtsuResult o = threshold_otsu(in);
  EXPECT_GT(o.threshold, 60);
  EXPECT_LT(o.threshold, 140);
  const Mask3 want = fill_holes(keep_largest_component(o.mask, 6), 6);
  const Mask3 got = read_image<std::uint8_t>(dir / "mask.nii.gz");
  ASSERT_TRUE(got.geometry().same_grid(img.geometry(), 1e-5));
  EXPECT_EQ(got.voxels(), want.voxels());
  // The cavity got filled and the speck dropped.
  EXPECT_EQ(got(15, 14, 10), 1);
  EXPECT_EQ(got(30, 1, 0), 0);
  EXPECT_EQ(nibabel_summary(dir / "mask.nii.gz"), our_summary(want));
}

TEST(ImageThresholdTool, ValueAndRangeOnIntegerImage) {
  const fs::path dir = test::temp_dir();
  Image3<std::int16_t> img({12, 10, 8}, {0.9, 0.9, 2.0});
  std::mt19937 rng(2);
  for (auto& v : img.voxels()) v = static_cast<std::int16_t>(static_cast<int>(rng() % 2000) - 1000);
  write_image(img, dir / "in.nii");
  auto r = test::run_tool("image-threshold", "'" + (dir / "in.nii").string() + "' -o '" +
                                                 (dir / "v.nii").string() + "' --value 250 --keep-all");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_image<std::uint8_t>(dir / "v.nii").voxels(), threshold_value(img, 250).voxels());
  r = test::run_tool("image-threshold", "'" + (dir / "in.nii").string() + "' -o '" + (dir / "r.nii").string() +
                                            "' --range -100 100 --keep-all");
  ASSERT_EQ(r.status, 0) << r.output;
  const Mask3 want = threshold_range(img, -100, 100);
  EXPECT_EQ(read_image<std::uint8_t>(dir / "r.nii").voxels(), want.voxels());
  EXPECT_EQ(nibabel_summary(dir / "r.nii"), our_summary(want));
}

TEST(ImageThresholdTool, BadOptionsExitTwoWithoutOutput) {
  const fs::path dir = test::temp_dir();
  write_image(test_image(), dir / "in.nii");
  const std::string in = "'" + (dir / "in.nii").string() + "' ";
  const fs::path out = dir / "out.nii";
  const std::string o = "-o '" + out.string() + "' ";
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {Case{in + o, "exactly one"},
                        Case{in + o + "--value 3 --otsu", "excludes"},
                        Case{in + o + "--range 5 2", "range"},
                        Case{in + o + "--otsu --connectivity 8", "connectivity"},
                        Case{in + o + "--otsu --bins 1", "bins"},
                        Case{"'" + (dir / "missing.nii").string() + "' " + o + "--otsu", "missing.nii"},
                        Case{in + "-o " + in + "--otsu", "input"}}) {
    const auto r = test::run_tool("image-threshold", c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // The input survived the attempt to overwrite it.
  EXPECT_EQ(read_image<float>(dir / "in.nii").size(), test_image().size());
  // A constant image has no Otsu threshold: exit 2, the file named.
  write_image(Image3<float>({4, 4, 4}, {1, 1, 1}, 7.0f), dir / "flat.nii");
  const auto r = test::run_tool("image-threshold", "'" + (dir / "flat.nii").string() + "' " + o + "--otsu");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("flat.nii"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(ImageMorphologyTool, EachOpMatchesTheLibrary) {
  const fs::path dir = test::temp_dir();
  const Mask3 mask = threshold_value(test_image(), 100.0);
  write_image(mask, dir / "mask.nii.gz");
  const Mask3 in = read_image<std::uint8_t>(dir / "mask.nii.gz");
  for (const char* op : {"erode", "dilate", "open", "close"}) {
    const fs::path out = dir / (std::string(op) + ".nii.gz");
    const auto r = test::run_tool("image-morphology", "'" + (dir / "mask.nii.gz").string() + "' -o '" +
                                                          out.string() + "' --op " + op + " --radius 2.5 --keep-all");
    ASSERT_EQ(r.status, 0) << r.output;
    // 2.5 mm on 1.0 x 1.1 x 1.6 mm voxels: 2 x 2 x 1 voxels.
    EXPECT_NE(r.output.find("radius 2.5 mm (2x2x1 voxels)"), std::string::npos) << r.output;
    const Mask3 want = morphology(in, parse_morphology_op(op), 2.5);
    const Mask3 got = read_image<std::uint8_t>(out);
    EXPECT_EQ(got.voxels(), want.voxels()) << op;
    EXPECT_EQ(nibabel_summary(out), our_summary(want)) << op;
  }
  const fs::path out = dir / "post.nii";
  const auto r = test::run_tool("image-morphology", "'" + (dir / "mask.nii.gz").string() + "' -o '" + out.string() +
                                                        "' --op open --radius 1.2 --fill-holes");  // largest, 6-connected: the defaults
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_image<std::uint8_t>(out).voxels(),
            fill_holes(keep_largest_component(opening(in, 1.2), 6), 6).voxels());
}

TEST(ImageMorphologyTool, BadOptionsExitTwoWithoutOutput) {
  const fs::path dir = test::temp_dir();
  write_image(threshold_value(test_image(), 100.0), dir / "mask.nii");
  Image3<std::int16_t> labels({5, 5, 5}, {1, 1, 1}, 300);
  write_image(labels, dir / "labels.nii");
  const std::string in = "'" + (dir / "mask.nii").string() + "' ";
  const fs::path out = dir / "out.nii";
  const std::string o = "-o '" + out.string() + "' ";
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {Case{in + o + "--op thin --radius 2", "op"},
                        Case{in + o + "--op erode", "radius"},
                        Case{in + o + "--op erode --radius -1", "radius"},
                        Case{in + o + "--op erode --radius 2 --connectivity 4", "connectivity"},
                        Case{"'" + (dir / "labels.nii").string() + "' " + o + "--op erode --radius 1", "labels.nii"},
                        Case{in + "-o " + in + "--op dilate --radius 1", "input"}}) {
    const auto r = test::run_tool("image-morphology", c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "' "; }

TEST(ImageToolsFrame, OneFrameOfADicomFolderOr4dFile) {
  const fs::path dicom = test::sunnybrook_case() / "dicom";
  if (!fs::exists(dicom)) GTEST_SKIP() << "no Sunnybrook data at " << dicom;
  const fs::path dir = test::temp_dir();
  // image-threshold on frame 19 (ED) of the DICOM folder: the library on the same frame.
  auto r = test::run_tool("image-threshold", quoted(dicom) + "-o " + quoted(dir / "ed.nii.gz") + "--value 300 --frame 19 --keep-all");
  ASSERT_EQ(r.status, 0) << r.output;
  const Image3<std::int32_t> ed = read_image_frame<std::int32_t>(dicom, 19);
  const Mask3 want = threshold_value(ed, 300);
  const Mask3 got = read_image<std::uint8_t>(dir / "ed.nii.gz");
  EXPECT_TRUE(got.geometry().same_grid(ed.geometry(), 1e-4));
  EXPECT_EQ(got.voxels(), want.voxels());
  EXPECT_GT(count_nonzero(got), 1000u);
  // Without --frame a 4D input is refused, naming the option; a frame beyond the last too.
  const fs::path out = dir / "out.nii.gz";
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {quoted(dicom) + "-o " + quoted(out) + "--value 300", "--frame"},
           {quoted(dicom) + "-o " + quoted(out) + "--value 300 --frame 20", "frame 20 does not exist"},
           {quoted(dicom) + "-o " + quoted(out) + "--value 300 --frame -1", "frame"},
           {quoted(dicom) + "-o " + quoted(out) + "--value 300 --frame -2", "frame"}}) {
    r = test::run_tool("image-threshold", args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  // image-morphology on frame 1 of a 3-frame 4D mask.
  Sequence4 masks;
  for (int f = 0; f < 3; ++f) {
    const Mask3 m = threshold_value(test_image(), 60.0 + 40.0 * f);
    Image3<float> fm = m.like<float>();
    for (std::size_t v = 0; v < m.size(); ++v) fm[v] = m[v];
    masks.frames.push_back(std::move(fm));
    masks.times_ms.push_back(40.0 * f);
  }
  write_sequence(masks, dir / "masks.nii.gz");
  r = test::run_tool("image-morphology", quoted(dir / "masks.nii.gz") + "-o " + quoted(dir / "closed.nii.gz") +
                                             "--op close --radius 2 --frame 1 --keep-all");
  ASSERT_EQ(r.status, 0) << r.output;
  // (The library on frame 1 as the tool reads it: NIfTI-1 keeps the affine in float32.)
  const Mask3 frame1 = read_image_frame<std::uint8_t>(dir / "masks.nii.gz", 1);
  EXPECT_EQ(frame1.voxels(), threshold_value(test_image(), 100.0).voxels());
  EXPECT_EQ(read_image<std::uint8_t>(dir / "closed.nii.gz").voxels(),
            morphology(frame1, MorphologyOp::close, 2.0).voxels());
  r = test::run_tool("image-morphology", quoted(dir / "masks.nii.gz") + "-o " + quoted(out) + "--op close --radius 2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("3 frames"), std::string::npos) << r.output;
  // surface-from-mask on the DICOM folder's frame 19 gives the surface of that frame written
  // alone (as .h5: float64 affine, so the vertices are the same to the last digit).
  write_image(read_image_frame<float>(dicom, 19), dir / "ed.h5");
  r = test::run_tool("surface-from-mask", quoted(dicom) + "-o " + quoted(dir / "a.obj") + "--iso 300 --frame 19 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_tool("surface-from-mask", quoted(dir / "ed.h5") + "-o " + quoted(dir / "b.obj") + "--iso 300 -q");
  ASSERT_EQ(r.status, 0) << r.output;
  // The geometry, not the '#' lines (each file records the command that made it).
  auto geometry_lines = [](const fs::path& p) {
    std::ifstream f(p);
    std::string line, out;
    while (std::getline(f, line))
      if (line.rfind("#", 0) != 0) out += line + '\n';
    return out;
  };
  const std::string sa = geometry_lines(dir / "a.obj"), sb = geometry_lines(dir / "b.obj");
  EXPECT_GT(sa.size(), 10000u);
  EXPECT_EQ(sa, sb);
  // label-mesh: --frame picks a frame of --label-image, so it needs --label-image.
  r = test::run_tool("label-mesh", quoted(dir / "m.h5") + "-o " + quoted(dir / "n.h5") + "--frame 2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--frame"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace proheart
