// Vector images (3 components per voxel, fibre directions): NIfTI written with intent VECTOR and
// dims (nx, ny, nz, 1, 3), read back by nibabel; FSL-style 4D files of 3 volumes written by
// nibabel read back here; a scalar image refused with its header field named.

#include <gtest/gtest.h>

#include <random>

#include "image/image_io.h"
#include "test_image_io_support.h"
#include "test_support.h"

namespace proheart {
namespace {

VectorImage3 random_field(unsigned seed) {
  VectorImage3 v(ImageGeometry{Vec3i(7, 5, 3), test::oblique_affine()}, Eigen::Vector3f::Zero());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  for (auto& x : v.voxels()) x = Eigen::Vector3f(u(rng), u(rng), u(rng));
  return v;
}

}  // namespace

TEST(VectorImageIo, NiftiRoundTripAndNibabelReadsTheComponents) {
  const auto dir = test::temp_dir();
  const VectorImage3 v = random_field(3);
  const auto path = dir / "fibres.nii.gz";
  write_vector_image(v, path);
  const VectorImage3 back = read_vector_image(path);
  ASSERT_TRUE(back.geometry().same_grid(v.geometry(), 1e-6));
  for (std::size_t n = 0; n < v.size(); ++n) EXPECT_EQ(back[n], v[n]) << "voxel " << n;

  // nibabel: shape (7, 5, 3, 1, 3), intent vector, component c of voxel (i, j, k) at [i, j, k, 0, c].
  std::ostringstream code;
  code << "import nibabel as nib, numpy as np\n"
       << "img = nib.load('" << path.string() << "')\n"
       << "d = np.asanyarray(img.dataobj)\n"
       << "assert d.shape == (7, 5, 3, 1, 3), d.shape\n"
       << "assert img.header.get_intent()[0] == 'vector', img.header.get_intent()\n"
       << "print(' '.join('%.9g' % x for x in d[2, 1, 0, 0, :]), ' '.join('%.9g' % x for x in d[6, 4, 2, 0, :]))\n"
       << "print(' '.join('%.6f' % x for x in img.affine[:3].ravel()))\n";
  const auto r = test::run_python(code.str());
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  for (const Eigen::Vector3f& expect : {v(2, 1, 0), v(6, 4, 2)})
    for (int c = 0; c < 3; ++c) {
      float x;
      in >> x;
      EXPECT_FLOAT_EQ(x, expect[c]);
    }
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 4; ++col) {
      double a;
      in >> a;
      EXPECT_NEAR(a, v.affine()(row, col), 1e-5);
    }
}

TEST(VectorImageIo, ReadsAFourDimensionalFileOfThreeVolumes) {
  // FSL's dtifit writes V1 as (nx, ny, nz, 3).
  const auto dir = test::temp_dir();
  const auto path = dir / "v1.nii.gz";
  const auto r = test::run_python(
      "import nibabel as nib, numpy as np\n"
      "d = np.zeros((4, 3, 2, 3), np.float32)\n"
      "for i in range(4):\n"
      "  for j in range(3):\n"
      "    for k in range(2):\n"
      "      d[i, j, k] = (i, 10 * j, 100 * k + 1)\n"
      "aff = np.diag([2.0, 3.0, 4.0, 1.0]); aff[:3, 3] = (5, 6, 7)\n"
      "nib.save(nib.Nifti1Image(d, aff), '" +
      path.string() + "')\n");
  ASSERT_EQ(r.status, 0) << r.output;
  const VectorImage3 v = read_vector_image(path);
  ASSERT_EQ(v.dims(), Vec3i(4, 3, 2));
  EXPECT_NEAR((v.index_to_world(Vec3(1, 1, 1)) - Vec3(7, 9, 11)).norm(), 0, 1e-6);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) EXPECT_EQ(v(i, j, k), Eigen::Vector3f(i, 10 * j, 100 * k + 1));
}

TEST(VectorImageIo, AScalarImageOrAnotherFormatIsRefused) {
  const auto dir = test::temp_dir();
  const auto scalar = dir / "scalar.nii.gz";
  write_image(test::test_image<float>(), scalar);
  try {
    read_vector_image(scalar);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), scalar.string());
    EXPECT_EQ(e.field(), "dim[4]");
  }
  try {
    write_vector_image(random_field(1), dir / "fibres.mha");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "output");
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "fibres.mha"));
}

}  // namespace proheart
