#include "image/shape_interpolation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "image/distance_transform.h"

namespace proheart {
namespace {

constexpr float kAbsent = std::numeric_limits<float>::infinity();
/// Distances are clamped to this (mm) so that a slice all inside a label stays finite.
constexpr double kFar = 1e6;

/// The two in-plane axes of slice axis `a`, in increasing order.
std::pair<int, int> plane_axes(int a) {
  if (a == 0) return {1, 2};
  if (a == 1) return {0, 2};
  return {0, 1};
}

/// 2D signed distance (mm) of one slice's region, zero level halfway between the pixel centres
/// inside and outside: the voxel-centre distance of distance_transform.h moved by half the finer
/// pixel size towards the boundary. `inside` holds np * nq flags (p fastest).
std::vector<float> slice_sdf(const std::vector<std::uint8_t>& inside, int np, int nq, double wp, double wq) {
  // One slice of a 3D transform: the outside of the grid counts as background, so the slice's
  // spacing along the third axis is made far larger than any in-plane distance.
  Mask3 m(Vec3i(np, nq, 1), Vec3(wp, wq, 10 * kFar), 0);
  std::copy(inside.begin(), inside.end(), m.data());
  const Image3<double> d = signed_distance_transform(m);
  const double h = 0.5 * std::min(wp, wq);
  std::vector<float> out(inside.size());
  for (std::size_t n = 0; n < out.size(); ++n) {
    double v = std::clamp(d[n], -kFar, kFar);
    v = v < 0 ? v + h : v - h;
    out[n] = static_cast<float>(v);
  }
  return out;
}

}  // namespace

SliceGeometry slice_geometry(const ImageGeometry& geometry) {
  const Vec3 w = geometry.spacing();
  SliceGeometry g;
  g.axis = 2;
  for (int a = 1; a >= 0; --a)
    if (w[a] > w[g.axis]) g.axis = a;
  const auto [b, c] = plane_axes(g.axis);
  g.slice_spacing_mm = w[g.axis];
  g.in_plane_spacing_mm = std::min(w[b], w[c]);
  g.ratio = g.in_plane_spacing_mm > 0 ? g.slice_spacing_mm / g.in_plane_spacing_mm : 1.0;
  return g;
}

nlohmann::json ShapeInterpolationReport::to_json() const {
  return {{"method", "shape-based interpolation (per-slice 2D signed distance, linear between slices)"},
          {"slice_axis", input.axis},
          {"input_slice_spacing_mm", input.slice_spacing_mm},
          {"in_plane_spacing_mm", input.in_plane_spacing_mm},
          {"anisotropy", input.ratio},
          {"fine_slices_per_slice", fine_slices_per_slice},
          {"output_slice_spacing_mm", output_slice_spacing_mm},
          {"output_dims", {output_dims.x(), output_dims.y(), output_dims.z()}},
          {"labelled_slices", {first_slice, last_slice}},
          {"caps", "each label held to the outer face of its last slice (half a slice), closed flat"},
          {"base_slice", base_slice},
          {"base_point_mm", {base_point_mm.x(), base_point_mm.y(), base_point_mm.z()}},
          {"base_normal", {base_normal.x(), base_normal.y(), base_normal.z()}},
          {"apex_slice", apex_slice},
          {"apex_cap_mm", apex_cap_mm},
          {"fine_slices_beyond_image", slices_beyond_image},
          {"sealed_voxels", sealed_voxels},
          {"summary", summary}};
}

Labels3 interpolate_slices(const Labels3& labels, const ShapeInterpolationParams& params,
                           ShapeInterpolationReport* report) {
  PROHEART_REQUIRE(std::isfinite(params.slice_spacing_mm) && params.slice_spacing_mm >= 0, "", "slice_spacing_mm",
                   "must be >= 0 mm (0 = the in-plane spacing), got " << params.slice_spacing_mm);
  PROHEART_REQUIRE((params.cavity_label > 0) == (params.wall_label > 0), "",
                   params.cavity_label > 0 ? "wall_label" : "cavity_label",
                   "the apex closure needs both a cavity and a wall label (or neither), got cavity "
                       << params.cavity_label << ", wall " << params.wall_label);
  PROHEART_REQUIRE(params.margin_voxels >= 0, "", "margin_voxels", "must be >= 0, got " << params.margin_voxels);
  ShapeInterpolationReport rep;
  rep.input = slice_geometry(labels.geometry());
  const int a = rep.input.axis;
  const auto axes_bc = plane_axes(a);  // not a structured binding: clang 14 cannot capture one in a lambda
  const int b = axes_bc.first, c = axes_bc.second;
  const Vec3i dims = labels.dims();
  const Vec3 w = labels.spacing();
  auto at = [&](int p, int q, int s) -> std::int32_t {
    Vec3i ijk;
    ijk[a] = s;
    ijk[b] = p;
    ijk[c] = q;
    return labels(ijk.x(), ijk.y(), ijk.z());
  };

  // Bounding box of the labels (in-plane p, q and slices s) and the label values.
  int p0 = dims[b], p1 = -1, q0 = dims[c], q1 = -1, s0 = dims[a], s1 = -1;
  std::map<int, int> index_of;  // label value -> 0..L-1
  for (int s = 0; s < dims[a]; ++s)
    for (int q = 0; q < dims[c]; ++q)
      for (int p = 0; p < dims[b]; ++p) {
        const int v = at(p, q, s);
        if (v == 0) continue;
        p0 = std::min(p0, p), p1 = std::max(p1, p);
        q0 = std::min(q0, q), q1 = std::max(q1, q);
        s0 = std::min(s0, s), s1 = std::max(s1, s);
        index_of.emplace(v, 0);
      }
  PROHEART_REQUIRE(s1 >= 0, "", "labels", "no labelled voxel: nothing to interpolate");
  {
    int n = 0;
    for (auto& [v, i] : index_of) i = n++;
  }
  std::vector<int> value_of(index_of.size());
  for (const auto& [v, i] : index_of) value_of[i] = v;
  const int L = static_cast<int>(value_of.size());
  p0 = std::max(0, p0 - params.margin_voxels), p1 = std::min(dims[b] - 1, p1 + params.margin_voxels);
  q0 = std::max(0, q0 - params.margin_voxels), q1 = std::min(dims[c] - 1, q1 + params.margin_voxels);
  const int np = p1 - p0 + 1, nq = q1 - q0 + 1, ns = s1 - s0 + 1;
  const std::size_t plane = static_cast<std::size_t>(np) * static_cast<std::size_t>(nq);
  rep.first_slice = s0;
  rep.last_slice = s1;

  // Nesting order: labels enclosed by others in-plane (cavities) first, the wall last. A label's
  // score is the share of its in-plane boundary (4-neighbour pixel edges to another value, or to
  // the crop's border) that meets the background.
  std::vector<double> bg_edges(L, 0), all_edges(L, 0);
  for (int s = s0; s <= s1; ++s)
    for (int q = q0; q <= q1; ++q)
      for (int p = p0; p <= p1; ++p) {
        const int v = at(p, q, s);
        if (v == 0) continue;
        const int l = index_of.at(v);
        const int nb[4][2] = {{p - 1, q}, {p + 1, q}, {p, q - 1}, {p, q + 1}};
        for (const auto& e : nb) {
          const int o = (e[0] < p0 || e[0] > p1 || e[1] < q0 || e[1] > q1) ? 0 : at(e[0], e[1], s);
          if (o == v) continue;
          all_edges[l] += 1;
          if (o == 0) bg_edges[l] += 1;
        }
      }
  std::vector<int> order(L);  // order[k] = label index of nesting level k
  for (int l = 0; l < L; ++l) order[l] = l;
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
    return bg_edges[x] / std::max(1.0, all_edges[x]) < bg_edges[y] / std::max(1.0, all_edges[y]);
  });
  std::vector<int> level_of(L);
  for (int k = 0; k < L; ++k) level_of[order[k]] = k;

  // Per slice: the signed distance of each cumulative union U_k = labels of levels 0..k (U_{L-1}
  // is the union of all labels), and the pixel count of each label.
  std::vector<std::vector<std::vector<float>>> sdf(ns, std::vector<std::vector<float>>(L));
  std::vector<std::vector<std::size_t>> area(ns, std::vector<std::size_t>(L, 0));
  for (int s = 0; s < ns; ++s) {
    std::vector<int> lev(plane, -1);
    for (int q = 0; q < nq; ++q)
      for (int p = 0; p < np; ++p) {
        const int v = at(p0 + p, q0 + q, s0 + s);
        if (v == 0) continue;
        const int l = index_of.at(v);
        lev[static_cast<std::size_t>(p) + static_cast<std::size_t>(np) * q] = level_of[l];
        ++area[s][l];
      }
    std::vector<std::uint8_t> in(plane);
    for (int k = 0; k < L; ++k) {
      bool any = false;
      for (std::size_t m = 0; m < plane; ++m) {
        in[m] = lev[m] >= 0 && lev[m] <= k;
        any = any || in[m];
      }
      if (any) sdf[s][k] = slice_sdf(in, np, nq, w[b], w[c]);
    }
  }

  // Apex closure: the cavity in both end slices, the smaller end closed by the wall.
  int apex = -1;  // 0: the first slice s0, 1: the last s1
  double cap_mm = 0;
  std::ostringstream apex_note;
  if (params.cavity_label > 0) {
    const auto ic = index_of.find(params.cavity_label), iw = index_of.find(params.wall_label);
    if (ic != index_of.end() && iw != index_of.end() && ns > 1) {
      const int lc = ic->second;
      const std::size_t first = area[0][lc], last = area[ns - 1][lc];
      // The base: the end the cavity reaches (the larger one if it reaches both).
      if (first > 0 || last > 0) {
        const bool base_last = last >= first;
        const double u = base_last ? s1 + 0.5 : s0 - 0.5;
        Vec3 mid = Vec3::Zero();
        mid[b] = 0.5 * (p0 + p1);
        mid[c] = 0.5 * (q0 + q1);
        mid[a] = u;
        Vec3 e = Vec3::Zero();
        e[a] = base_last ? 1.0 : -1.0;
        rep.base_slice = base_last ? s1 : s0;
        rep.base_point_mm = labels.index_to_world(mid);
        rep.base_normal = (labels.affine().block<3, 3>(0, 0) * e).normalized();
      }
      if (first > 0 && last > 0) {
        apex = last <= first ? 1 : 0;
        const int se = apex == 1 ? ns - 1 : 0;
        // Wall thickness: from the outer contour of the end slice (union pixels with a
        // 4-neighbour outside it, or on the crop's border) to the cavity, median.
        const auto& du = sdf[se][L - 1];
        const auto& dc = sdf[se][level_of[lc]];
        const double h = 0.5 * std::min(w[b], w[c]);
        std::vector<double> t;
        for (int q = 0; q < nq; ++q)
          for (int p = 0; p < np; ++p) {
            const std::size_t n = static_cast<std::size_t>(p) + static_cast<std::size_t>(np) * q;
            if (du[n] >= 0) continue;
            const bool edge = p == 0 || q == 0 || p == np - 1 || q == nq - 1 || du[n - 1] > 0 || du[n + 1] > 0 ||
                              du[n - np] > 0 || du[n + np] > 0;
            if (edge) t.push_back(std::max(0.0, static_cast<double>(dc[n]) + h));
          }
        std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
        cap_mm = t.empty() ? 0.0 : t[t.size() / 2];
        apex_note << "the cavity (label " << params.cavity_label << ") reaches both end slices; the smaller end (slice "
                  << s0 + se << ", " << (apex == 1 ? last : first) << " pixels against " << (apex == 1 ? first : last)
                  << ") is taken as the apex and closed beyond the stack by a rounded cap of label " << params.wall_label;
      }
    }
  }

  // The fine grid along the slice axis.
  const double target = params.slice_spacing_mm > 0 ? params.slice_spacing_mm : rep.input.in_plane_spacing_mm;
  const int n = std::max(1, static_cast<int>(std::lround(rep.input.slice_spacing_mm / target)));
  const double dz = rep.input.slice_spacing_mm / n;
  if (apex >= 0) cap_mm = std::max(cap_mm, 2 * std::max(dz, std::min(w[b], w[c])));
  const int ext = apex >= 0 ? static_cast<int>(std::ceil(cap_mm / dz)) : 0;
  const int pad_lo = 1 + (apex == 0 ? ext : 0), pad_hi = 1 + (apex == 1 ? ext : 0);
  const int nf = ns * n + pad_lo + pad_hi;
  auto u_of = [&](int f) { return s0 - 0.5 + (f - pad_lo + 0.5) / n; };  // input slice index

  ImageGeometry g;
  g.dims = dims;
  g.dims[b] = np;
  g.dims[c] = nq;
  g.dims[a] = nf;
  g.affine = labels.affine();
  g.affine.block<3, 1>(0, a) /= n;
  Vec3 origin = Vec3::Zero();
  origin[b] = p0;
  origin[c] = q0;
  origin[a] = u_of(0);
  g.affine.block<3, 1>(0, 3) = labels.index_to_world(origin);
  Labels3 out(g, 0);
  auto put = [&](int p, int q, int f, std::int32_t v) {
    Vec3i ijk;
    ijk[a] = f;
    ijk[b] = p;
    ijk[c] = q;
    out(ijk.x(), ijk.y(), ijk.z()) = v;
  };

  // Interpolated signed distance of union U_k between slices s and s+1 (relative to s0; either
  // may be outside 0..ns-1, i.e. absent) at pixel m: an absent side takes |d| of the other. A
  // fine voxel inside U_{L-1} takes the label of the first level k whose union holds it.
  auto slice_of = [&](int s, int k) -> const std::vector<float>* {
    if (s < 0 || s >= ns || sdf[s][k].empty()) return nullptr;
    return &sdf[s][k];
  };
  for (int f = 0; f < nf; ++f) {
    const double u = u_of(f) - s0;
    const int s = static_cast<int>(std::floor(u));
    const double t = u - s;
    std::vector<std::pair<const std::vector<float>*, const std::vector<float>*>> side(L);
    for (int k = 0; k < L; ++k) side[k] = {slice_of(s, k), slice_of(s + 1, k)};
    if (!side[L - 1].first && !side[L - 1].second) continue;
    auto value = [&](int k, std::size_t m) {
      const auto [A, B] = side[k];
      if (!A && !B) return static_cast<double>(kAbsent);
      const double da = A ? (*A)[m] : std::abs((*B)[m]);
      const double db = B ? (*B)[m] : std::abs((*A)[m]);
      return (1 - t) * da + t * db;
    };
    for (int q = 0; q < nq; ++q)
      for (int p = 0; p < np; ++p) {
        const std::size_t m = static_cast<std::size_t>(p) + static_cast<std::size_t>(np) * q;
        if (value(L - 1, m) >= 0) continue;
        int k = 0;
        while (k < L - 1 && value(k, m) >= 0) ++k;
        put(p, q, f, value_of[order[k]]);
      }
  }

  // Seal: an inner-level voxel (a cavity) 6-adjacent to the background inside the stack's extent
  // becomes the outermost label. Each slice's wall separates its cavity from the background, but
  // where the wall is thin and the outline moves fast between slices, one fine slice's cavity can
  // sit against the next one's background; the wall then gets one voxel more there. Background
  // beyond the stack's end faces does not count: a cavity is open at the base.
  {
    const int outer = value_of[order[L - 1]];
    std::vector<std::size_t> seal;
    auto inside_stack = [&](int f) {
      const double u = u_of(f);
      return u > s0 - 0.5 && u < s1 + 0.5;
    };
    for (int f = 0; f < nf; ++f) {
      if (!inside_stack(f)) continue;
      for (int q = 0; q < nq; ++q)
        for (int p = 0; p < np; ++p) {
          Vec3i ijk;
          ijk[a] = f, ijk[b] = p, ijk[c] = q;
          const std::int32_t v = out(ijk.x(), ijk.y(), ijk.z());
          if (v == 0 || v == outer) continue;
          bool touches = false;
          for (int d = 0; d < 6 && !touches; ++d) {
            Vec3i o = ijk;
            o[d / 2] += d % 2 ? 1 : -1;
            if (!out.inside(o.x(), o.y(), o.z())) continue;
            if (d / 2 == a && !inside_stack(o[a])) continue;
            touches = out(o.x(), o.y(), o.z()) == 0;
          }
          if (touches) seal.push_back(out.index(ijk.x(), ijk.y(), ijk.z()));
        }
    }
    for (std::size_t m : seal) out[m] = outer;
    rep.sealed_voxels = seal.size();
  }

  // The apex cap beyond the end slice's outer face.
  if (apex >= 0) {
    const int se = apex == 1 ? ns - 1 : 0;
    const auto& du = sdf[se][L - 1];
    const auto& dc = sdf[se][level_of[index_of.at(params.cavity_label)]];
    const double face = apex == 1 ? s1 + 0.5 : s0 - 0.5;
    for (int f = 0; f < nf; ++f) {
      const double z = (apex == 1 ? u_of(f) - face : face - u_of(f)) * rep.input.slice_spacing_mm;
      if (z <= 0 || z > cap_mm) continue;
      const double reach = std::sqrt(cap_mm * cap_mm - z * z);
      for (int q = 0; q < nq; ++q)
        for (int p = 0; p < np; ++p) {
          const std::size_t m = static_cast<std::size_t>(p) + static_cast<std::size_t>(np) * q;
          if (du[m] < 0 && dc[m] <= reach) put(p, q, f, params.wall_label);
        }
    }
    // Fine slices whose centres lie beyond the image's last slice face.
    for (int f = 0; f < nf; ++f) {
      const double u = u_of(f);
      if (u < -0.5 || u > dims[a] - 0.5) {
        bool any = false;
        for (int q = 0; q < nq && !any; ++q)
          for (int p = 0; p < np && !any; ++p) {
            Vec3i ijk;
            ijk[a] = f;
            ijk[b] = p;
            ijk[c] = q;
            any = out(ijk.x(), ijk.y(), ijk.z()) != 0;
          }
        if (any) ++rep.slices_beyond_image;
      }
    }
    rep.apex_slice = s0 + se;
    rep.apex_cap_mm = cap_mm;
  }

  rep.fine_slices_per_slice = n;
  rep.output_slice_spacing_mm = dz;
  rep.output_dims = g.dims;
  std::ostringstream os;
  os << "thick slices: " << ns << " labelled slices " << rep.input.slice_spacing_mm << " mm apart (in-plane "
     << rep.input.in_plane_spacing_mm << " mm, ratio " << rep.input.ratio << "), shape-based interpolation to " << ns * n
     << " slices " << dz << " mm apart; each label ends half a slice beyond its last slice";
  if (rep.sealed_voxels > 0) os << "; " << rep.sealed_voxels << " cavity voxel(s) against the background became wall";
  if (apex >= 0)
    os << "; " << apex_note.str() << " " << cap_mm << " mm thick (" << rep.slices_beyond_image
       << " fine slices beyond the image)";
  rep.summary = os.str();
  if (report) *report = rep;
  return out;
}

Mask3 interpolate_slices(const Mask3& mask, const ShapeInterpolationParams& params, ShapeInterpolationReport* report) {
  Labels3 L = mask.like<std::int32_t>(0);
  for (std::size_t i = 0; i < mask.size(); ++i) L[i] = mask[i] ? 1 : 0;
  ShapeInterpolationParams p = params;
  p.cavity_label = p.wall_label = 0;
  const Labels3 out = interpolate_slices(L, p, report);
  Mask3 m = out.like<std::uint8_t>(0);
  for (std::size_t i = 0; i < out.size(); ++i) m[i] = out[i] ? 1 : 0;
  return m;
}

}  // namespace proheart
