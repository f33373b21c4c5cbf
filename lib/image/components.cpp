#include "image/components.h"

#include <array>
#include <cstdlib>

namespace proheart {

void require_connectivity(int connectivity) {
  PROHEART_REQUIRE(connectivity == 6 || connectivity == 18 || connectivity == 26, "",
                   "connectivity", "expected 6, 18 or 26, got " << connectivity);
}

int complementary_connectivity(int connectivity) {
  require_connectivity(connectivity);
  return connectivity == 6 ? 26 : 6;
}

namespace {

struct Offset {
  int di, dj, dk;
};

/// The neighbours that come before a voxel in storage order, for a connectivity.
std::vector<Offset> backward_offsets(int connectivity) {
  std::vector<Offset> out;
  const int max_l1 = connectivity == 6 ? 1 : connectivity == 18 ? 2 : 3;
  for (int dk = -1; dk <= 0; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const bool before = dk < 0 || (dk == 0 && (dj < 0 || (dj == 0 && di < 0)));
        if (before && std::abs(di) + std::abs(dj) + std::abs(dk) <= max_l1)
          out.push_back({di, dj, dk});
      }
  return out;
}

/// Union-find over provisional labels; the root of a set is its smallest label.
struct DisjointSets {
  std::vector<std::int32_t> parent{0};
  std::int32_t make() {
    parent.push_back(static_cast<std::int32_t>(parent.size()));
    return parent.back();
  }
  std::int32_t find(std::int32_t a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  }
  std::int32_t unite(std::int32_t a, std::int32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return a;
    if (a < b) std::swap(a, b);
    parent[a] = b;
    return b;
  }
};

/// Labels the voxels where (mask != 0) == `value`.
Components label(const Mask3& mask, int connectivity, bool value) {
  require_connectivity(connectivity);
  Components c;
  c.labels = mask.like<std::int32_t>(0);
  const int nx = mask.nx(), ny = mask.ny(), nz = mask.nz();
  const std::vector<Offset> offs = backward_offsets(connectivity);
  std::vector<std::ptrdiff_t> lin(offs.size());
  for (std::size_t o = 0; o < offs.size(); ++o)
    lin[o] = offs[o].di + static_cast<std::ptrdiff_t>(nx) * (offs[o].dj + static_cast<std::ptrdiff_t>(ny) * offs[o].dk);
  DisjointSets sets;
  const std::uint8_t* m = mask.data();
  std::int32_t* L = c.labels.data();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const std::size_t row = mask.index(0, j, k);
      for (int i = 0; i < nx; ++i) {
        const std::size_t n = row + static_cast<std::size_t>(i);
        if ((m[n] != 0) != value) continue;
        const bool interior = i > 0 && i + 1 < nx && j > 0 && j + 1 < ny && k > 0;
        std::int32_t l = 0;
        for (std::size_t o = 0; o < offs.size(); ++o) {
          if (!interior) {
            const int ii = i + offs[o].di, jj = j + offs[o].dj, kk = k + offs[o].dk;
            if (ii < 0 || ii >= nx || jj < 0 || jj >= ny || kk < 0) continue;
          }
          const std::int32_t ln = L[static_cast<std::ptrdiff_t>(n) + lin[o]];
          if (ln == 0) continue;
          l = l == 0 ? ln : (l == ln ? l : sets.unite(l, ln));
        }
        L[n] = l != 0 ? l : sets.make();
      }
    }
  // Final labels in order of the smallest provisional label, i.e. of the first voxel.
  const std::size_t np = sets.parent.size();
  std::vector<std::int32_t> final_label(np, 0);
  for (std::size_t p = 1; p < np; ++p) {
    const std::int32_t r = sets.find(static_cast<std::int32_t>(p));
    final_label[p] = r == static_cast<std::int32_t>(p) ? ++c.count : final_label[r];
  }
  c.sizes.assign(static_cast<std::size_t>(c.count) + 1, 0);
  for (std::size_t n = 0; n < c.labels.size(); ++n) {
    L[n] = final_label[L[n]];
    ++c.sizes[L[n]];
  }
  return c;
}

}  // namespace

Components connected_components(const Mask3& mask, int connectivity) {
  return label(mask, connectivity, true);
}

Mask3 keep_largest_component(const Mask3& mask, int connectivity) {
  const Components c = connected_components(mask, connectivity);
  Mask3 out(mask.geometry(), 0);
  if (c.count == 0) return out;
  int best = 1;
  for (int l = 2; l <= c.count; ++l)
    if (c.sizes[l] > c.sizes[best]) best = l;
  for (std::size_t n = 0; n < out.size(); ++n) out[n] = c.labels[n] == best ? 1 : 0;
  return out;
}

Mask3 fill_holes(const Mask3& mask, int connectivity) {
  const int bg = complementary_connectivity(connectivity);
  const Components c = label(mask, bg, false);
  // Background components that touch a face of the grid are not holes.
  std::vector<std::uint8_t> open_bg(static_cast<std::size_t>(c.count) + 1, 0);
  const int nx = mask.nx(), ny = mask.ny(), nz = mask.nz();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const bool face = k == 0 || k == nz - 1 || j == 0 || j == ny - 1;
      if (face) {
        for (int i = 0; i < nx; ++i) open_bg[c.labels(i, j, k)] = 1;
      } else if (nx > 0) {
        open_bg[c.labels(0, j, k)] = 1;
        open_bg[c.labels(nx - 1, j, k)] = 1;
      }
    }
  Mask3 out(mask.geometry(), 0);
  for (std::size_t n = 0; n < out.size(); ++n) {
    const std::int32_t l = c.labels[n];
    out[n] = (l == 0 || !open_bg[l]) ? 1 : 0;
  }
  return out;
}

}  // namespace proheart
