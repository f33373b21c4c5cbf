#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/types.h"
#include "test_support.h"

namespace proheart {

TEST(AtomicFile, RenamedOnlyOnCommit) {
  const auto dir = test::temp_dir();
  const auto target = dir / "out.nii.gz";
  {
    AtomicFile f(target);
    EXPECT_EQ(file_extension(f.temp_path()), ".nii.gz");
    std::ofstream(f.temp_path()) << "partial";
  }  // destroyed without commit: nothing left
  EXPECT_FALSE(std::filesystem::exists(target));
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  {
    AtomicFile f(target);
    std::ofstream(f.temp_path()) << "complete";
    f.commit();
  }
  std::ifstream in(target);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "complete");
}

TEST(AtomicFile, RefusesToOverwriteAnInput) {
  const auto dir = test::temp_dir();
  std::ofstream(dir / "a.nii") << "x";
  EXPECT_THROW(require_not_an_input(dir / "." / "a.nii", {dir / "a.nii"}), InputError);
  EXPECT_NO_THROW(require_not_an_input(dir / "b.nii", {dir / "a.nii"}));
}

TEST(FileExtension, KeepsGz) {
  EXPECT_EQ(file_extension("a/b.NII.GZ"), ".nii.gz");
  EXPECT_EQ(file_extension("x.vtu"), ".vtu");
  EXPECT_EQ(file_extension("noext"), "");
}

TEST(InputError, NamesFileAndField) {
  try {
    PROHEART_REQUIRE(1 == 2, "f.nii", "dim[1]", "must be positive, got " << -3);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "f.nii: dim[1]: must be positive, got -3");
    EXPECT_EQ(e.field(), "dim[1]");
  }
}

TEST(BBox3, ContainsWhatItWasGiven) {
  Points P(3, 3);
  P << 0, 0, 0, 1, 2, 3, -1, 5, 2;
  const BBox3 b = bounding_box(P);
  EXPECT_EQ(b.lo, Vec3(-1, 0, 0));
  EXPECT_EQ(b.hi, Vec3(1, 5, 3));
  EXPECT_TRUE(BBox3{}.empty());
}

}  // namespace proheart

#include <random>

#include "core/point_grid.h"

namespace proheart {

TEST(PointGrid, NearestMatchesBruteForce) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 10);
  Points P(500, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << g(rng), g(rng), 0.2 * g(rng);
  const PointGrid grid(P);
  for (int q = 0; q < 300; ++q) {
    const Vec3 x(3 * g(rng), 3 * g(rng), g(rng));  // also far outside the set
    Eigen::Index best = 0;
    (P.rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&best);
    const auto hit = grid.nearest(x);
    EXPECT_NEAR(hit.distance, (P.row(best).transpose() - x).norm(), 1e-12);
  }
}

}  // namespace proheart

namespace proheart {

TEST(PointGrid, NearestWithinARadius) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-20, 20);
  Points P(400, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << u(rng), u(rng), u(rng);
  const PointGrid grid(P);
  for (int q = 0; q < 300; ++q) {
    const Vec3 x(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const double r = 0.5 + std::abs(u(rng)) / 4;
    const double best = (P.rowwise() - x.transpose()).rowwise().norm().minCoeff();
    const auto hit = grid.nearest_within(x, r);
    if (best <= r) EXPECT_NEAR(hit.distance, best, 1e-12);
    else EXPECT_EQ(hit.index, -1);
  }
}

}  // namespace proheart
