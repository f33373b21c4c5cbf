// Hostile surface files: absurd coordinates (CGAL ran unbounded on a 1e308 vertex), element
// counts no file can hold (a 240-byte PLY looped 10^12 times), forged zlib block headers in a
// .vtp (sizes that wrap around 64 bits allocated 2^63 bytes: exit 1). Each is an InputError
// naming the file and the field, at once.

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "core/bounds.h"
#include "core/error.h"
#include "surface/surface_io.h"
#include "test_support.h"

namespace proheart {
namespace {

namespace fs = std::filesystem;

void expect_refused(const fs::path& p, const std::string& field, const std::string& needle) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    read_surface(p);
    ADD_FAILURE() << "no error reading " << p;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), p.string()) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0) << p;
}

TEST(SurfaceAbsurd, CoordinatesBeyondAKilometreAreRefused) {
  const fs::path d = test::temp_dir();
  std::ofstream(d / "big.obj") << "v 0 0 0\nv 1e308 0 0\nv 0 1 0\nf 1 2 3\n";
  expect_refused(d / "big.obj", "line 2 (v)", "expected within +-1e+06 mm");
  std::ofstream(d / "int.obj") << "v 0 0 0\nv 1 0 0\nv 0 -2147483649 0\nf 1 2 3\n";
  expect_refused(d / "int.obj", "line 3 (v)", "(0, -2.14748e+09, 0) mm");
  std::ofstream(d / "index.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -2147483649\n";
  expect_refused(d / "index.obj", "face 0 (line 4)", "vertex index");
  std::ofstream(d / "big.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                  "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                  "end_header\n0 0 0\n1 0 0\n0 3e38 0\n3 0 1 2\n";
  expect_refused(d / "big.ply", "vertex 2", "expected within");
  std::ofstream(d / "idx.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                  "property float z\nelement face 1\nproperty list uchar double vertex_indices\n"
                                  "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1e300\n";
  expect_refused(d / "idx.ply", "face 0 (vertex_indices)", "bad vertex index 1e+300");
  // The bound itself reads: a heart 1 km from the origin is still a surface.
  std::ofstream(d / "far.obj") << "v 999999 0 0\nv 1e6 0 0\nv 999999 1 0\nf 1 2 3\n";
  EXPECT_EQ(read_surface(d / "far.obj").V.rows(), 3);
}

TEST(SurfaceAbsurd, PlyElementCountsAreBoundedByTheFile) {
  const fs::path d = test::temp_dir();
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\nelement face 1\nproperty list uchar int vertex_indices\n";
  std::ofstream(d / "junk.ply") << head << "element junk 1000000000000\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_LT(fs::file_size(d / "junk.ply"), 260u);
  expect_refused(d / "junk.ply", "element junk", "declares 1000000000000 junk rows, but only 26 bytes follow the header");
  std::ofstream(d / "many.ply") << "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
                                   "property float y\nproperty float z\nend_header\n";
  expect_refused(d / "many.ply", "element vertex", "declares 1000000000000 vertex rows, but only 0 bytes");
  // An element without properties and a count the file can hold is skipped, as PLY means.
  std::ofstream(d / "empty.ply") << head << "element junk 5\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(read_surface(d / "empty.ply").F.rows(), 1);
}

TEST(SurfaceAbsurd, ForgedZlibBlockHeadersInAVtp) {
  const fs::path d = test::temp_dir();
  // Three Float32 points (36 bytes) in a zlib-compressed binary DataArray whose header is
  // forged: 3 blocks of 2^63 bytes (2 x 2^63 wraps to 0, so the sizes "add up" to 36), and 2^61
  // blocks (2^61 x 8 header bytes wrap to 0).
  const auto r = test::run_python(R"(
import base64, struct, zlib
pts = struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 1, 0)
def vtp(header_words, payload):
    h = base64.b64encode(struct.pack('<%dQ' % len(header_words), *header_words)).decode()
    p = base64.b64encode(payload).decode()
    return ('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64" compressor="vtkZLibDataCompressor">\n<PolyData><Piece NumberOfPoints="3" NumberOfPolys="0">\n'
            '<Points><DataArray type="Float32" NumberOfComponents="3" format="binary">' + h + p +
            '</DataArray></Points>\n</Piece></PolyData>\n</VTKFile>\n')
c = zlib.compress(pts)
open(')" + (d / "wrap.vtp").string() + R"(', 'w').write(vtp([3, 2**63, 36, len(c), len(c), len(c)], c * 3))
open(')" + (d / "count.vtp").string() + R"(', 'w').write(vtp([2**61, 36, 0, len(c)], c))
open(')" + (d / "csize.vtp").string() + R"(', 'w').write(vtp([1, 36, 0, 2**62], c))
open(')" + (d / "good.vtp").string() + R"(', 'w').write(vtp([1, 36, 0, len(c)], c))
)");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_refused(d / "wrap.vtp", "Points", "declares 3 blocks of 9223372036854775808 bytes");
  expect_refused(d / "count.vtp", "Points", "2305843009213693952 blocks declared");
  expect_refused(d / "csize.vtp", "Points", "a compressed block of 4611686018427387904 bytes is declared");
  const TriMesh good = read_surface(d / "good.vtp");
  ASSERT_EQ(good.V.rows(), 3);
  EXPECT_EQ(good.V(1, 0), 1.0);
}

}  // namespace
}  // namespace proheart
