#pragma once
// Shared by the DICOM and contour tests: where the real Sunnybrook case lives, and bad series made
// from its files by editing tags with GDCM's own reader and writer (no hand-written DICOM).

#include <gdcmAttribute.h>
#include <gdcmDataElement.h>
#include <gdcmReader.h>
#include <gdcmWriter.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "image/image3.h"
#include "test_support.h"

namespace proheart::test {

/// The real case lives in shared/, beside the checkout (CI lays a copy of it there).
inline const std::filesystem::path& sunnybrook_case() {
  static const std::filesystem::path dir = [] {
    const auto beside = source_dir().parent_path() / "shared" / "data" / "sunnybrook-SCD0000301";
    return std::filesystem::exists(beside) ? beside : std::filesystem::path("/work/shared/data/sunnybrook-SCD0000301");
  }();
  return dir;
}

/// DICOM file n of the case (1..200: slice (n-1)/20 of the NIfTI's order, phase (n-1)%20).
inline std::filesystem::path sunnybrook_dicom(int n) {
  return sunnybrook_case() / "dicom" / (std::to_string(n) + ".dcm");
}

/// Copies `in` to `out` with `edit` applied to its data set (GDCM reads and writes the file).
inline void edit_dicom(const std::filesystem::path& in, const std::filesystem::path& out,
                       const std::function<void(gdcm::DataSet&)>& edit) {
  gdcm::Reader r;
  r.SetFileName(in.c_str());
  ASSERT_TRUE(r.Read()) << in;
  edit(r.GetFile().GetDataSet());
  gdcm::Writer w;
  w.SetFile(r.GetFile());
  w.SetFileName(out.c_str());
  ASSERT_TRUE(w.Write()) << out;
}

/// Sets a text tag (DS, IS, UI, LO, CS ...), padded to even length as DICOM requires.
inline void set_text(gdcm::DataSet& ds, std::uint16_t group, std::uint16_t element, gdcm::VR vr, std::string value) {
  if (value.size() % 2) value += (vr == gdcm::VR::UI ? '\0' : ' ');
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  de.SetByteValue(value.data(), static_cast<std::uint32_t>(value.size()));
  ds.Replace(de);
}

/// Makes the image `rows` x `cols` (the first rows*cols pixels of its data, 16 bits each).
inline void crop_pixels(gdcm::DataSet& ds, std::uint16_t rows, std::uint16_t cols) {
  gdcm::Attribute<0x0028, 0x0010> r{rows};
  gdcm::Attribute<0x0028, 0x0011> c{cols};
  ds.Replace(r.GetAsDataElement());
  ds.Replace(c.GetAsDataElement());
  gdcm::DataElement pd = ds.GetDataElement(gdcm::Tag(0x7fe0, 0x0010));
  const gdcm::ByteValue* bv = pd.GetByteValue();
  std::vector<char> bytes(bv->GetPointer(), bv->GetPointer() + std::size_t{rows} * cols * 2);
  pd.SetByteValue(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
  ds.Replace(pd);
}

/// How image `a` sits on image `b` in world space: each voxel of `a` is mapped through a's affine
/// and b's inverse affine; it must land on a voxel of b (within `tol` index units).
struct WorldSpaceMatch {
  std::size_t voxels = 0;       ///< voxels of a
  std::size_t off_grid = 0;     ///< landing off b's voxel centres or outside b
  std::size_t differing = 0;    ///< landing on a voxel of b with another value
  double max_offset = 0;        ///< the largest distance (index units) to the nearest voxel centre of b
};

template <class T, class U>
WorldSpaceMatch match_in_world(const Image3<T>& a, const Image3<U>& b, double tol = 1e-3) {
  WorldSpaceMatch m;
  const Mat4 to_b = b.affine().inverse() * a.affine();
  for (int k = 0; k < a.nz(); ++k)
    for (int j = 0; j < a.ny(); ++j)
      for (int i = 0; i < a.nx(); ++i) {
        ++m.voxels;
        const Vec3 u = (to_b * Eigen::Vector4d(i, j, k, 1)).head<3>();
        const Vec3 r = u.array().round();
        const double off = (u - r).cwiseAbs().maxCoeff();
        m.max_offset = std::max(m.max_offset, off);
        const Vec3i v = r.cast<int>();
        if (off > tol || !b.inside(v.x(), v.y(), v.z())) {
          ++m.off_grid;
          continue;
        }
        if (static_cast<double>(a(i, j, k)) != static_cast<double>(b(v.x(), v.y(), v.z()))) ++m.differing;
      }
  return m;
}

}  // namespace proheart::test
