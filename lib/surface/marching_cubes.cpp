// Marching cubes: case tables generated from the topology rule, and a single-pass kernel with
// per-slice edge caches.
//
// Table generation (once, at first use), for each of the 256 inside/outside patterns of a cube:
//   1. On each of the 6 faces, walk the 4 corners counter-clockwise seen from outside the cube.
//      Each maximal run of inside corners gives one directed segment, from the edge where the
//      walk enters the run to the edge where it leaves it, so the inside corners lie on the
//      segment's right seen from outside. On an ambiguous face the two inside corners are two
//      runs: they are separated (inside 6-connected).
//   2. Every crossed edge then has one incoming and one outgoing segment: the segments form
//      closed loops on the cube's boundary.
//   3. The inside corners fall into components under cube-edge adjacency. A component's
//      neighbourhood is a disk on the cube's boundary (one loop: triangulated as a fan) except
//      the hexagon of six corners around a body diagonal whose two ends are outside, whose
//      neighbourhood is an annulus (two loops: joined by a tube, the outside corners connected
//      through the cube: outside 26-connected).
// Fans and strips keep the loop direction, so every triangle is outward (normal toward outside).

#include "surface/marching_cubes.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/mman.h>

namespace proheart {
namespace {

constexpr int kMaxTriangles = 16;

struct CaseTable {
  std::array<std::array<std::int8_t, 3 * kMaxTriangles>, 256> edges{};
  std::array<std::uint8_t, 256> count{};
};

int corner_bit(int corner, int axis) { return (corner >> axis) & 1; }

/// The two corners of cube edge e.
std::array<int, 2> edge_corners(int e) {
  const int axis = e >> 2, r = e & 3;
  const int a1 = axis == 0 ? 1 : 0;  // the two other axes in x,y,z order
  const int a2 = axis == 2 ? 1 : 2;
  const int c0 = ((r & 1) << a1) | ((r >> 1) << a2);
  return {c0, c0 | (1 << axis)};
}

int edge_of(int ca, int cb) {
  for (int e = 0; e < 12; ++e) {
    const auto c = edge_corners(e);
    if ((c[0] == ca && c[1] == cb) || (c[0] == cb && c[1] == ca)) return e;
  }
  throw std::logic_error("marching cubes table: corners are not a cube edge");
}

std::array<double, 3> edge_midpoint(int e) {
  const auto c = edge_corners(e);
  std::array<double, 3> p{};
  for (int a = 0; a < 3; ++a) p[a] = 0.5 * (corner_bit(c[0], a) + corner_bit(c[1], a));
  return p;
}

double dist(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

/// Do cube edges e1 and e2 lie on a common face of the cube?
bool share_face(int e1, int e2) {
  const auto a = edge_corners(e1), b = edge_corners(e2);
  for (int axis = 0; axis < 3; ++axis) {
    const int v = corner_bit(a[0], axis);
    if (corner_bit(a[1], axis) == v && corner_bit(b[0], axis) == v && corner_bit(b[1], axis) == v) return true;
  }
  return false;
}

/// Triangulates a loop of crossed edges as a disk, keeping the loop direction. A diagonal between
/// two edges on a common cube face is forbidden: the neighbouring cube could use the same chord,
/// and the edge would get four triangles. Among the allowed triangulations, the one with the
/// shortest diagonals (between edge midpoints) is taken (minimum-weight triangulation by dynamic
/// programming over sub-polygons).
void triangulate_loop(const std::vector<int>& L, std::vector<int>& tris) {
  const int n = static_cast<int>(L.size());
  constexpr double kInf = 1e300;
  auto weight = [&](int i, int j) -> double {  // diagonal i-j (i < j), 0 for loop sides
    if (j == i + 1 || (i == 0 && j == n - 1)) return 0.0;
    if (share_face(L[i], L[j])) return kInf;
    return dist(edge_midpoint(L[i]), edge_midpoint(L[j]));
  };
  std::vector<double> cost(n * n, 0.0);
  std::vector<int> split(n * n, -1);
  for (int len = 2; len < n; ++len)
    for (int i = 0; i + len < n; ++i) {
      const int j = i + len;
      double best = kInf;
      for (int k = i + 1; k < j; ++k) {
        const double c = cost[i * n + k] + cost[k * n + j] + weight(i, k) + weight(k, j);
        if (c < best) {
          best = c;
          split[i * n + j] = k;
        }
      }
      cost[i * n + j] = best;
    }
  if (!(cost[n - 1] < kInf)) throw std::logic_error("marching cubes table: no valid triangulation of a loop");
  std::vector<std::pair<int, int>> todo{{0, n - 1}};
  while (!todo.empty()) {
    const auto [i, j] = todo.back();
    todo.pop_back();
    if (j - i < 2) continue;
    const int k = split[i * n + j];
    tris.insert(tris.end(), {L[i], L[k], L[j]});
    todo.emplace_back(i, k);
    todo.emplace_back(k, j);
  }
}

void build_case(int c, CaseTable& T) {
  auto inside = [c](int corner) { return (c >> corner) & 1; };
  std::array<int, 12> next;
  std::array<int, 12> owner;  // an inside corner next to the segment leaving this edge
  next.fill(-1);
  owner.fill(-1);
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      // (u,v) corners (0,0),(1,0),(1,1),(0,1) are counter-clockwise seen from +axis.
      std::array<int, 4> q;
      const int uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int m = 0; m < 4; ++m) q[m] = (side << axis) | (uv[m][0] << u) | (uv[m][1] << v);
      if (side == 0) std::swap(q[1], q[3]);  // seen from -axis (outside) the order reverses
      for (int m = 0; m < 4; ++m) {
        // A run of inside corners starts at q[m] when q[m-1] is outside and q[m] inside.
        const int prev = q[(m + 3) % 4];
        if (!(inside(q[m]) && !inside(prev))) continue;
        int n = m;
        while (inside(q[(n + 1) % 4])) n = (n + 1) % 4;
        const int enter = edge_of(prev, q[m]);
        const int exit = edge_of(q[n], q[(n + 1) % 4]);
        if (next[enter] != -1) throw std::logic_error("marching cubes table: edge has two successors");
        next[enter] = exit;
        owner[enter] = q[m];
      }
    }
  }
  // Loops.
  std::vector<std::vector<int>> loops;
  std::vector<int> loop_owner;
  std::array<bool, 12> used{};
  for (int e = 0; e < 12; ++e) {
    if (next[e] == -1 || used[e]) continue;
    std::vector<int> loop;
    int x = e;
    while (!used[x]) {
      used[x] = true;
      loop.push_back(x);
      x = next[x];
      if (x == -1) throw std::logic_error("marching cubes table: open loop");
    }
    if (x != e) throw std::logic_error("marching cubes table: loop does not close");
    loops.push_back(loop);
    loop_owner.push_back(owner[e]);
  }
  // Components of inside corners under cube-edge adjacency.
  std::array<int, 8> comp;
  comp.fill(-1);
  int ncomp = 0;
  for (int s = 0; s < 8; ++s) {
    if (!inside(s) || comp[s] != -1) continue;
    std::vector<int> stack{s};
    comp[s] = ncomp;
    while (!stack.empty()) {
      const int x = stack.back();
      stack.pop_back();
      for (int a = 0; a < 3; ++a) {
        const int y = x ^ (1 << a);
        if (inside(y) && comp[y] == -1) {
          comp[y] = ncomp;
          stack.push_back(y);
        }
      }
    }
    ++ncomp;
  }
  std::vector<int> tris;
  for (int k = 0; k < ncomp; ++k) {
    std::vector<int> mine;
    for (std::size_t l = 0; l < loops.size(); ++l)
      if (comp[loop_owner[l]] == k) mine.push_back(static_cast<int>(l));
    if (mine.size() == 1) {
      triangulate_loop(loops[mine[0]], tris);
    } else if (mine.size() == 2) {
      const auto& A = loops[mine[0]];
      const auto& B = loops[mine[1]];
      if (A.size() != 3 || B.size() != 3)
        throw std::logic_error("marching cubes table: unexpected annulus");
      int best_s = 0;
      double best_len = 1e300;
      for (int s = 0; s < 3; ++s) {
        double len = 0;
        for (int i = 0; i < 3; ++i) len += dist(edge_midpoint(A[i]), edge_midpoint(B[((s - i) % 3 + 3) % 3]));
        if (len < best_len) {
          best_len = len;
          best_s = s;
        }
      }
      for (int i = 0; i < 3; ++i) {
        const int b0 = B[((best_s - i) % 3 + 3) % 3];
        const int b1 = B[((best_s - i - 1) % 3 + 3) % 3];
        const int a0 = A[i], a1 = A[(i + 1) % 3];
        tris.insert(tris.end(), {a0, a1, b0});
        tris.insert(tris.end(), {b1, b0, a1});
      }
    } else if (!mine.empty()) {
      throw std::logic_error("marching cubes table: component with " + std::to_string(mine.size()) + " loops");
    }
  }
  if (tris.size() > 3 * kMaxTriangles) throw std::logic_error("marching cubes table: too many triangles");
  T.count[c] = static_cast<std::uint8_t>(tris.size() / 3);
  for (std::size_t i = 0; i < tris.size(); ++i) T.edges[c][i] = static_cast<std::int8_t>(tris[i]);
}

const CaseTable& case_table() {
  static const CaseTable table = [] {
    CaseTable T;
    for (int c = 0; c < 256; ++c) build_case(c, T);
    return T;
  }();
  return table;
}

/// Asks the kernel for transparent huge pages on the 2 MB-aligned interior of a fresh buffer: the
/// outputs are written once, front to back, and 4 KB page faults would otherwise cost more than
/// the writing (measured on the benchmark machine).
void advise_huge_pages(void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t e = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (e > b) ::madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

/// Output rows written in place into the result matrix. It grows geometrically into a fresh
/// (huge-page advised, untouched) matrix and copies what was written; the final shrink to size is
/// a realloc that does not move. `room(k)` makes room for k more values and returns where to write
/// them; `commit(k)` counts them.
template <class Matrix>
class GrowingRows {
 public:
  using T = typename Matrix::Scalar;
  GrowingRows(Matrix& m, Eigen::Index initial_rows) : m_(m) {
    m_.resize(std::max<Eigen::Index>(initial_rows, 1024), 3);
    advise_huge_pages(m_.data(), static_cast<std::size_t>(m_.size()) * sizeof(T));
  }
  T* room(std::size_t k) {
    if (count_ + k > static_cast<std::size_t>(m_.size())) grow(k);
    return m_.data() + count_;
  }
  void commit(std::size_t k) { count_ += k; }
  std::size_t size() const { return count_; }
  void finish() { m_.conservativeResize(static_cast<Eigen::Index>(count_ / 3), 3); }

 private:
  void grow(std::size_t k) {
    Matrix bigger;
    bigger.resize(2 * m_.rows() + static_cast<Eigen::Index>(k / 3 + 1), 3);
    advise_huge_pages(bigger.data(), static_cast<std::size_t>(bigger.size()) * sizeof(T));
    if (count_) std::memcpy(bigger.data(), m_.data(), count_ * sizeof(T));
    m_.swap(bigger);
  }
  Matrix& m_;
  std::size_t count_ = 0;
};

/// Appends vertices (world mm) through the image affine.
struct VertexSink {
  GrowingRows<Points>& out;
  double A[3][3];
  double o[3];
  VertexSink(GrowingRows<Points>& buffer, const Mat4& affine) : out(buffer) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) A[r][c] = affine(r, c);
      o[r] = affine(r, 3);
    }
  }
  std::int32_t add(double x, double y, double z) {
    const auto id = static_cast<std::int32_t>(out.size() / 3);
    double* p = out.room(3);
    p[0] = A[0][0] * x + A[0][1] * y + A[0][2] * z + o[0];
    p[1] = A[1][0] * x + A[1][1] * y + A[1][2] * z + o[1];
    p[2] = A[2][0] * x + A[2][1] * y + A[2][2] * z + o[2];
    out.commit(3);
    return id;
  }
};

/// The kernel. `inside(v)`: is the voxel value v inside; `frac(a, b)`: the crossing's fraction
/// (0..1) from a voxel of value a (lower index) to its neighbour of value b.
template <class T, class Inside, class Frac>
TriMesh mc_kernel(const Image3<T>& img, Inside inside, Frac frac) {
  TriMesh mesh;
  const int nx = img.nx(), ny = img.ny(), nz = img.nz();
  if (nx <= 0 || ny <= 0 || nz <= 0) {
    mesh.V.resize(0, 3);
    mesh.F.resize(0, 3);
    return mesh;
  }
  const CaseTable& table = case_table();
  const int W = nx + 2, H = ny + 2;  // padded slice
  const std::size_t S = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  const T* data = img.data();
  const std::size_t sx = static_cast<std::size_t>(nx), sxy = sx * static_cast<std::size_t>(ny);

  std::vector<std::uint8_t> bits[2] = {std::vector<std::uint8_t>(S, 0), std::vector<std::uint8_t>(S, 0)};
  constexpr int kNone = INT_MAX / 2;
  std::vector<int> lo[2] = {std::vector<int>(H, kNone), std::vector<int>(H, kNone)};
  std::vector<int> hi[2] = {std::vector<int>(H, -1), std::vector<int>(H, -1)};
  std::vector<std::int32_t> xe[2] = {std::vector<std::int32_t>(S, -1), std::vector<std::int32_t>(S, -1)};
  std::vector<std::int32_t> ye[2] = {std::vector<std::int32_t>(S, -1), std::vector<std::int32_t>(S, -1)};
  std::vector<std::int32_t> ze(S, -1);

  // First guess of the output size: a few crossings per voxel of the bounding box's faces.
  const Eigen::Index guess = 2 * (static_cast<Eigen::Index>(nx) * ny + static_cast<Eigen::Index>(ny) * nz +
                                  static_cast<Eigen::Index>(nz) * nx);
  GrowingRows<Points> verts(mesh.V, guess);
  GrowingRows<Triangles> tris(mesh.F, 2 * guess);
  VertexSink sink(verts, img.affine());
  const bool flip = img.affine().template block<3, 3>(0, 0).determinant() < 0;

  auto value = [&](int i, int j, int k) -> T {
    return data[static_cast<std::size_t>(i) + sx * static_cast<std::size_t>(j) + sxy * static_cast<std::size_t>(k)];
  };
  auto fraction = [&](int i0, int j0, int k0, int i1, int j1, int k1) -> double {
    // Actual voxel indices; a corner outside the image is the padding: midpoint.
    if (i0 < 0 || j0 < 0 || k0 < 0 || i1 >= nx || j1 >= ny || k1 >= nz) return 0.5;
    const double t = frac(value(i0, j0, k0), value(i1, j1, k1));
    if (!(t >= 0.0 && t <= 1.0))
      throw InputError("", "voxel (" + std::to_string(i0) + "," + std::to_string(j0) + "," + std::to_string(k0) + ")",
                       "NaN or infinite value next to the surface: the crossing is undefined");
    return t;
  };

  // Per-edge lookup into the caches, set for each slab: id = base[e][cell + delta[e]].
  const std::int32_t* base[12];
  int delta[12];

  for (int K = 1; K <= nz + 1; ++K) {
    const int cur = K & 1, prev = cur ^ 1;
    std::uint8_t* B = bits[cur].data();
    const std::uint8_t* Bp = bits[prev].data();
    int* L = lo[cur].data();
    int* R = hi[cur].data();
    const int* Lp = lo[prev].data();
    const int* Rp = hi[prev].data();
    std::int32_t* X = xe[cur].data();
    std::int32_t* Y = ye[cur].data();
    const int k = K - 1;  // actual slice index of padded slice K
    // 1. Inside bits of slice K and x-edge vertices.
    if (K <= nz) {
      for (int J = 1; J <= ny; ++J) {
        const T* row = data + sxy * static_cast<std::size_t>(k) + sx * static_cast<std::size_t>(J - 1);
        std::uint8_t* b = B + static_cast<std::size_t>(J) * W + 1;
        for (int i = 0; i < nx; ++i) b[i] = inside(row[i]) ? 1 : 0;
      }
    } else {
      std::fill(bits[cur].begin(), bits[cur].end(), 0);
    }
    for (int J = 0; J < H; ++J) {
      L[J] = kNone;
      R[J] = -1;
      if (J == 0 || J == H - 1 || K > nz) continue;
      const std::uint8_t* b = B + static_cast<std::size_t>(J) * W;
      int I = 0;
      while (I <= nx) {
        // Skip 8 edges at a time where the row is constant.
        if (I + 9 <= W) {
          std::uint64_t w0, w1;
          std::memcpy(&w0, b + I, 8);
          std::memcpy(&w1, b + I + 1, 8);
          if (w0 == w1) {
            I += 8;
            continue;
          }
        }
        if (b[I] != b[I + 1]) {
          L[J] = std::min(L[J], I);
          R[J] = I;
          X[static_cast<std::size_t>(J) * W + I] =
              sink.add(I - 1 + fraction(I - 1, J - 1, k, I, J - 1, k), J - 1, k);
        }
        ++I;
      }
    }
    // 2. y-edge vertices in slice K (between rows J and J+1).
    if (K <= nz) {
      for (int J = 0; J < H - 1; ++J) {
        const int a = std::min(L[J], L[J + 1]) + 1, z = std::max(R[J], R[J + 1]);
        const std::uint8_t* b0 = B + static_cast<std::size_t>(J) * W;
        const std::uint8_t* b1 = b0 + W;
        for (int I = a; I <= z; ++I)
          if (b0[I] != b1[I])
            Y[static_cast<std::size_t>(J) * W + I] = sink.add(I - 1, J - 1 + fraction(I - 1, J - 1, k, I - 1, J, k), k);
      }
    }
    // 3. z-edge vertices between slices K-1 and K.
    for (int J = 1; J < H - 1; ++J) {
      const int a = std::min(L[J], Lp[J]) + 1, z = std::max(R[J], Rp[J]);
      const std::uint8_t* b0 = Bp + static_cast<std::size_t>(J) * W;
      const std::uint8_t* b1 = B + static_cast<std::size_t>(J) * W;
      for (int I = a; I <= z; ++I)
        if (b0[I] != b1[I])
          ze[static_cast<std::size_t>(J) * W + I] = sink.add(I - 1, J - 1, k - 1 + fraction(I - 1, J - 1, k - 1, I - 1, J - 1, k));
    }
    // 4. Cubes of the slab (K-1, K).
    for (int e = 0; e < 12; ++e) {
      const int axis = e >> 2, r = e & 3;
      if (axis == 0) {  // offsets (dy, dz)
        base[e] = xe[(r >> 1) ? cur : prev].data();
        delta[e] = (r & 1) * W;
      } else if (axis == 1) {  // (dx, dz)
        base[e] = ye[(r >> 1) ? cur : prev].data();
        delta[e] = (r & 1);
      } else {  // (dx, dy)
        base[e] = ze.data();
        delta[e] = (r & 1) + (r >> 1) * W;
      }
    }
    for (int J = 0; J < H - 1; ++J) {
      const int a = std::min(std::min(Lp[J], Lp[J + 1]), std::min(L[J], L[J + 1]));
      const int z = std::max(std::max(Rp[J], Rp[J + 1]), std::max(R[J], R[J + 1]));
      if (a > z) continue;
      const std::uint8_t* p0 = Bp + static_cast<std::size_t>(J) * W;
      const std::uint8_t* p1 = p0 + W;
      const std::uint8_t* c0 = B + static_cast<std::size_t>(J) * W;
      const std::uint8_t* c1 = c0 + W;
      const int cellrow = J * W;
      int left = p0[a] | (p1[a] << 2) | (c0[a] << 4) | (c1[a] << 6);
      for (int I = a; I <= z; ++I) {
        const int right = p0[I + 1] | (p1[I + 1] << 2) | (c0[I + 1] << 4) | (c1[I + 1] << 6);
        const int c = left | (right << 1);
        left = right;
        const int n = table.count[c];
        if (n == 0) continue;
        const std::int8_t* te = table.edges[c].data();
        const int cell = cellrow + I;
        std::int32_t* out = tris.room(3 * kMaxTriangles);
        for (int t = 0; t < n; ++t) {
          const std::int32_t v0 = base[te[3 * t]][cell + delta[te[3 * t]]];
          const std::int32_t v1 = base[te[3 * t + 1]][cell + delta[te[3 * t + 1]]];
          const std::int32_t v2 = base[te[3 * t + 2]][cell + delta[te[3 * t + 2]]];
          out[3 * t] = v0;
          out[3 * t + 1] = flip ? v2 : v1;
          out[3 * t + 2] = flip ? v1 : v2;
        }
        tris.commit(3 * static_cast<std::size_t>(n));
      }
    }
    // The z-edge cache is rewritten for every crossing of the next slab before it is read, and
    // the x/y caches of slice K are read only at crossed edges, which were all set above.
  }
  verts.finish();
  tris.finish();
  return mesh;
}

}  // namespace

namespace detail {
int marching_cubes_case(int c, std::int8_t* edges) {
  const CaseTable& T = case_table();
  for (int i = 0; i < 3 * T.count[c]; ++i) edges[i] = T.edges[c][i];
  return T.count[c];
}
}  // namespace detail

TriMesh marching_cubes(const Image3<float>& image, double iso) {
  const float fiso = static_cast<float>(iso);
  if (static_cast<double>(fiso) == iso) {
    return mc_kernel(image, [fiso](float v) { return v > fiso; },
                     [iso](float a, float b) { return (iso - a) / (static_cast<double>(b) - a); });
  }
  return mc_kernel(image, [iso](float v) { return static_cast<double>(v) > iso; },
                   [iso](float a, float b) { return (iso - a) / (static_cast<double>(b) - a); });
}

TriMesh marching_cubes(const Mask3& mask) {
  return mc_kernel(mask, [](std::uint8_t v) { return v != 0; }, [](std::uint8_t, std::uint8_t) { return 0.5; });
}

template <class T>
TriMesh marching_cubes_of(const Image3<T>& image, double iso) {
  return mc_kernel(image, [iso](T v) { return static_cast<double>(v) > iso; },
                   [iso](T a, T b) { return (iso - static_cast<double>(a)) / (static_cast<double>(b) - static_cast<double>(a)); });
}

template TriMesh marching_cubes_of<std::uint8_t>(const Image3<std::uint8_t>&, double);
template TriMesh marching_cubes_of<std::int16_t>(const Image3<std::int16_t>&, double);
template TriMesh marching_cubes_of<std::uint16_t>(const Image3<std::uint16_t>&, double);
template TriMesh marching_cubes_of<std::int32_t>(const Image3<std::int32_t>&, double);
template TriMesh marching_cubes_of<float>(const Image3<float>&, double);
template TriMesh marching_cubes_of<double>(const Image3<double>&, double);

}  // namespace proheart
