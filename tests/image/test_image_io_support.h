#pragma once
// Shared by tests/image/test_image_io*.cpp: small test images, reference files written by
// Python, byte patching of headers.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"
#include "image/image3.h"
#include "image/image_io.h"

namespace proheart::test {

/// An oblique affine (a rational rotation, anisotropic spacing, offset) whose entries are
/// float32-representable, so NIfTI-1 (float32 srow) stores it exactly. (No trigonometry: its
/// last bits could differ between translation units, constant-folded or not.)
inline Mat4 oblique_affine() {
  Mat3 rot;
  rot << 0.36, 0.48, -0.8, -0.8, 0.6, 0.0, 0.48, 0.64, 0.6;
  Mat4 a = Mat4::Identity();
  a.block<3, 3>(0, 0) = rot * Vec3(0.75, 1.25, 2.5).asDiagonal();
  a.block<3, 1>(0, 3) = Vec3(-12.5, 30.25, 7.0);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) a(r, c) = static_cast<double>(static_cast<float>(a(r, c)));
  return a;
}

/// A 7x5x3 image of T with distinct, type-spanning values on the oblique grid.
template <class T>
Image3<T> test_image(unsigned seed = 1) {
  ImageGeometry g;
  g.dims = Vec3i(7, 5, 3);
  g.affine = oblique_affine();
  Image3<T> im(g);
  std::mt19937 rng(seed);
  for (std::size_t v = 0; v < im.size(); ++v) {
    if constexpr (std::is_floating_point_v<T>) {
      im[v] = static_cast<T>(std::uniform_real_distribution<double>(-1e3, 1e3)(rng));
    } else {
      std::uniform_int_distribution<long long> d(std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max());
      im[v] = static_cast<T>(d(rng));
    }
  }
  // Include the type's extremes.
  im[0] = std::numeric_limits<T>::lowest();
  im[1] = std::numeric_limits<T>::max();
  return im;
}

/// Writes values as float64 little-endian, x fastest.
template <class T>
void write_f64(const Image3<T>& im, const std::filesystem::path& p) {
  std::vector<double> v(im.voxels().begin(), im.voxels().end());
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(v.data()),
                                           static_cast<std::streamsize>(v.size() * sizeof(double)));
}

inline std::vector<double> read_f64(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::vector<char> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<double> v(b.size() / sizeof(double));
  std::memcpy(v.data(), b.data(), v.size() * sizeof(double));
  return v;
}

/// A 4x4 matrix written by numpy.savetxt.
inline Mat4 read_matrix_txt(const std::filesystem::path& p) {
  std::ifstream f(p);
  Mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) f >> m(r, c);
  EXPECT_TRUE(static_cast<bool>(f)) << p;
  return m;
}

inline std::vector<char> read_bytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
inline void write_bytes(const std::filesystem::path& p, const std::vector<char>& b) {
  std::ofstream(p, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
}

/// Overwrites a value of type S at byte `offset` of a file (native = little-endian).
template <class S>
void poke(const std::filesystem::path& p, std::size_t offset, S value) {
  auto b = read_bytes(p);
  ASSERT_LE(offset + sizeof(S), b.size());
  std::memcpy(b.data() + offset, &value, sizeof(S));
  write_bytes(p, b);
}

inline void truncate_file(const std::filesystem::path& p, std::size_t size) {
  auto b = read_bytes(p);
  ASSERT_LT(size, b.size());
  b.resize(size);
  write_bytes(p, b);
}

/// Runs `f` and checks it throws InputError whose file and field are those given and whose
/// message names the field.
template <class F>
void expect_input_error(F&& f, const std::filesystem::path& file, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no InputError for " << file << " field " << field;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string()) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

inline std::size_t files_in(const std::filesystem::path& dir) {
  return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(dir),
                                                std::filesystem::directory_iterator()));
}

}  // namespace proheart::test
