#include "ep/cv_calibration.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/log.h"
#include "tetmesh/quality.h"
#include "tetmesh/structured.h"
#include "tetmesh/tetrahedralize.h"

namespace proheart {

std::string calibration_mesh_name(CalibrationMesh m) {
  return m == CalibrationMesh::kuhn_cable ? "cable" : "slab";
}

CalibrationMesh parse_calibration_mesh(const std::string& name, const std::string& source) {
  if (name == "slab") return CalibrationMesh::unstructured_slab;
  if (name == "cable") return CalibrationMesh::kuhn_cable;
  throw InputError(source, "calibration_mesh",
                   "unknown calibration mesh \"" + name + "\" (expected slab or cable)");
}

CableMeasurement measure_cable_cv(const CableParams& cp) {
  PROHEART_REQUIRE(cp.h > 0 && std::isfinite(cp.h), "cv calibration", "h", "must be > 0 mm");
  const double L = cp.length_mm > 0 ? cp.length_mm : std::max(20 * cp.h, 20.0);
  StructuredBoxParams bp;
  bp.cells = Vec3i(std::max(3, static_cast<int>(std::lround(L / cp.h))), 1, 1);
  bp.spacing = Vec3(L / bp.cells.x(), cp.h, cp.h);
  const TetMesh mesh = structured_box(bp);
  MonodomainParams ep = cp.ep;
  ep.conductivity.fibres.resize(mesh.tet_count(), 3);
  const Vec3 f = cp.across ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) ep.conductivity.fibres.row(t) = f.transpose();
  ep.conductivity.tet_scale.clear();
  const MonodomainSolver solver(mesh, ep, "cable");
  // Stimulate the first ~ max(1 mm, 2 cells) of the cable.
  Stimulus s;
  s.name = "cable end";
  const double stim_len = std::max(1.0, 2.0 * bp.spacing.x());
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i)
    if (mesh.points(i, 0) <= stim_len + 1e-9) s.nodes.push_back(static_cast<int>(i));
  s.duration_ms = 2.0 * ep.units.ms_per_unit;
  s.amplitude = 1.0;
  // Long enough for a front at a sixth of the continuous speed (coarse meshes are slower); the
  // run stops as soon as the far end activates.
  const double c_model = bistable_front_speed(ep.model, ep.conductivity.d0 * (cp.across ? ep.conductivity.r : 1.0));
  EpRunSettings rs;
  rs.duration_ms = (4.0 + 6.0 * L / std::max(c_model, 1e-6)) * ep.units.ms_per_unit;
  rs.stimuli = {s};
  rs.stop_when_activated = {static_cast<int>(structured_index(bp.cells, bp.cells.x(), 0, 0))};
  const EpResult r = solver.run(rs);
  const int i1 = bp.cells.x() / 3, i2 = 2 * bp.cells.x() / 3;
  const auto n1 = structured_index(bp.cells, i1, 0, 0), n2 = structured_index(bp.cells, i2, 0, 0);
  CableMeasurement m;
  m.front_ms = static_cast<double>(r.steps) * ep.dt_ms;
  const auto nend = structured_index(bp.cells, bp.cells.x(), 0, 0);
  if (r.activation_ms[n1] < 0 || r.activation_ms[n2] < 0 || r.activation_ms[nend] < 0) {
    m.blocked = true;
    return m;
  }
  m.cv_mm_per_ms = (mesh.points(n2, 0) - mesh.points(n1, 0)) / (r.activation_ms[n2] - r.activation_ms[n1]);
  return m;
}

Vec3 slab_size_for_mean_edge(double h) {
  const double side = std::max(14.0 * h, 10.0);
  return Vec3(side, side, std::max(4.0 * h, 3.0));
}

namespace {

TriMesh box_surface(const Vec3& size) {
  TriMesh s;
  s.V.resize(8, 3);
  for (int v = 0; v < 8; ++v)
    s.V.row(v) << (v & 1 ? size.x() : 0.0), (v & 2 ? size.y() : 0.0), (v & 4 ? size.z() : 0.0);
  s.F.resize(12, 3);
  // Outward, counter-clockwise seen from outside (vertex v = i + 2 j + 4 k at (i, j, k) * size).
  s.F << 0, 2, 3, 0, 3, 1,  // z = 0
      4, 5, 7, 4, 7, 6,     // z = size.z
      0, 1, 5, 0, 5, 4,     // y = 0
      2, 6, 7, 2, 7, 3,     // y = size.y
      0, 4, 6, 0, 6, 2,     // x = 0
      1, 3, 7, 1, 7, 5;     // x = size.x
  return s;
}

}  // namespace

Slab unstructured_slab(const SlabParams& sp) {
  const double h = sp.mean_edge_mm;
  PROHEART_REQUIRE(std::isfinite(h) && h > 1e-3 && h < 1e3, "cv calibration", "h",
                   "mean edge must be in (0.001, 1000) mm, got " << h);
  Slab S;
  S.size_mm = sp.size_mm.minCoeff() > 0 ? sp.size_mm : slab_size_for_mean_edge(h);
  PROHEART_REQUIRE(S.size_mm.allFinite() && S.size_mm.minCoeff() > 0 && S.size_mm.maxCoeff() < 1e5 * h,
                   "cv calibration", "slab size", "must be positive and finite, at most 1e5 mean edges");
  const TriMesh box = box_surface(S.size_mm);
  TetCriteria c;
  c.seed = sp.seed;
  double cell = h / 1.3;  // Mesh_3's mean edge is about 1.3 times its cell size
  double best_err = 1e300;
  for (int m = 0; m < 3; ++m) {
    c.cell_size_mm = c.facet_size_mm = cell;
    c.facet_distance_mm = std::min(0.5, cell / 4);
    TetMesh mesh = tetrahedralize_surface(box, c);
    const double e = tet_quality(mesh).mean_edge_mm;
    ++S.meshings;
    const double err = std::abs(e - h) / h;
    if (err < best_err) {
      best_err = err;
      S.mesh = std::move(mesh);
      S.mean_edge_mm = e;
      S.cell_size_mm = cell;
    }
    if (err <= sp.edge_rel_tol) break;
    cell *= h / e;
  }
  return S;
}

CableMeasurement measure_planar_front_cv(const TetMesh& mesh, const MonodomainParams& ep,
                                         const PlanarFrontParams& fp) {
  PROHEART_REQUIRE(fp.axis.allFinite() && fp.axis.norm() > 0, "cv calibration", "axis", "must be a non-zero vector");
  PROHEART_REQUIRE(fp.window_begin >= 0 && fp.window_begin < fp.window_end && fp.window_end <= 1, "cv calibration",
                   "window", "must satisfy 0 <= begin < end <= 1");
  const Vec3 a = fp.axis.normalized();
  const Eigen::VectorXd s = mesh.points * a;
  const double s0 = s.minCoeff(), L = s.maxCoeff() - s0;
  PROHEART_REQUIRE(L > 0, "cv calibration", "mesh", "has no extent along the axis");
  const double depth = fp.stimulus_depth_mm > 0 ? fp.stimulus_depth_mm : std::max(2.0, tet_quality(mesh).mean_edge_mm);
  Stimulus st;
  st.name = "planar front";
  std::vector<int> window;
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) {
    const double x = s[i] - s0;
    if (x <= depth + 1e-9) st.nodes.push_back(static_cast<int>(i));
    if (x >= fp.window_begin * L && x <= fp.window_end * L) window.push_back(static_cast<int>(i));
  }
  PROHEART_REQUIRE(window.size() >= 2, "cv calibration", "mesh", "fewer than 2 nodes in the measurement window");
  st.duration_ms = 2.0 * ep.units.ms_per_unit;
  st.amplitude = 1.0;
  const MonodomainSolver solver(mesh, ep, "planar front");
  // Long enough for a front at a sixth of the continuous speed along this axis.
  const Mat3 Dmean = [&] {
    Mat3 D = Mat3::Zero();
    for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) D += diffusion_tensor(ep.conductivity, t);
    return Mat3(D / static_cast<double>(mesh.tet_count()));
  }();
  const double c_model = bistable_front_speed(ep.model, std::max(a.dot(Dmean * a), 1e-12));
  EpRunSettings rs;
  rs.duration_ms = (4.0 + 6.0 * L / std::max(c_model, 1e-6)) * ep.units.ms_per_unit;
  rs.stimuli = {st};
  rs.stop_when_activated = window;
  const EpResult r = solver.run(rs);
  CableMeasurement m;
  m.front_ms = static_cast<double>(r.steps) * ep.dt_ms;
  double sx = 0, st_ = 0, sxx = 0, sxt = 0;
  for (int i : window) {
    const double t = r.activation_ms[i];
    if (t < 0) {
      m.blocked = true;
      return m;
    }
    const double x = s[i] - s0;
    sx += x, st_ += t, sxx += x * x, sxt += x * t;
  }
  const double n = static_cast<double>(window.size());
  const double slope = (sxt - sx * st_ / n) / (sxx - sx * sx / n);  // ms per mm
  if (!(slope > 0)) {
    m.blocked = true;
    return m;
  }
  m.cv_mm_per_ms = 1.0 / slope;
  return m;
}

namespace {

// Finds the diffusivity D (> 0, <= d_max) whose cable velocity is `target` (mm/ms), cv(D)
// increasing (0 when the front is blocked: a coarse P1 mesh stops a front whose upstroke it
// cannot resolve once D / h^2 falls below a threshold). A bracket [lo, hi] (lo slow or blocked,
// hi fast) is grown from the start value by cv ~ sqrt(D) steps (doubling past a block), then
// narrowed by interpolation of log cv against log D between measured ends (bisection in log D
// next to a blocked end). `measure(D)` returns the cable measurement.
template <class F>
double solve_diffusivity(F&& measure, double start, double d_max, double target, double rel_tol, int max_runs,
                         int& runs, double& cv_out, const char* field, double h) {
  double lo = 0, cv_lo = 0, hi = 0, cv_hi = 0;  // lo/hi = 0: not found yet
  double D = std::min(start, d_max);
  for (int it = 0; it < max_runs; ++it) {
    ++runs;
    const CableMeasurement m = measure(D);
    const double cv = m.blocked ? 0.0 : m.cv_mm_per_ms;
    PROHEART_DEBUG("cv calibration (" << field << "): h " << h << " D " << D << " -> cv " << cv
                                      << (m.blocked ? " (blocked)" : ""));
    if (cv > 0 && std::abs(cv - target) <= rel_tol * target) {
      cv_out = cv;
      return D;
    }
    if (cv < target) lo = D, cv_lo = cv;
    else hi = D, cv_hi = cv;
    double next;
    if (hi == 0) {
      if (lo >= d_max) break;  // even the largest allowed D is too slow
      next = cv > 0 ? D * std::max(1.05, std::min(4.0, (target / cv) * (target / cv))) : 2.0 * D;
      next = std::min(next, d_max);
    } else if (lo == 0) {
      next = D * std::min(0.95, std::max(0.25, (target / cv) * (target / cv)));
    } else if (cv_lo > 0) {
      // cv ~ D^alpha between the ends.
      const double alpha = std::log(cv_hi / cv_lo) / std::log(hi / lo);
      next = lo * std::exp(std::log(target / cv_lo) / std::max(alpha, 1e-3));
      // Keep away from the ends (regula falsi stalls otherwise).
      const double l = std::log(lo), u = std::log(hi), x = std::log(next);
      next = std::exp(std::clamp(x, l + 0.05 * (u - l), u - 0.05 * (u - l)));
    } else {
      next = std::sqrt(lo * hi);  // next to the block threshold: bisection in log D
    }
    D = next;
  }
  throw InputError("cv calibration", field,
                   "no conductivity gives " + std::to_string(target) + " mm/ms within " +
                       std::to_string(max_runs) + " cable runs at h = " + std::to_string(h) +
                       " mm (the front is blocked or too slow even at the largest diffusivity tried, " +
                       std::to_string(hi > 0 ? hi : lo) +
                       "): refine the mesh, lower the target or use the eikonal model");
}

}  // namespace

CvCalibrationResult calibrate_conduction(const CvCalibrationParams& p) {
  PROHEART_REQUIRE(p.target_cv_mm_per_ms > 0, "cv calibration", "target_cv", "must be > 0 mm/ms");
  PROHEART_REQUIRE(p.target_cv_across_mm_per_ms >= 0 && p.target_cv_across_mm_per_ms <= p.target_cv_mm_per_ms,
                   "cv calibration", "target_cv_across",
                   "must be in [0, target_cv] (0: keep r), got " << p.target_cv_across_mm_per_ms);
  Stopwatch watch;
  CvCalibrationResult R;
  R.mesh = p.mesh;
  R.d0_analytic = d0_for_front_speed(p.ep.model, p.target_cv_mm_per_ms, p.ep.units.ms_per_unit);
  PROHEART_REQUIRE(p.h > 0 && std::isfinite(p.h), "cv calibration", "h", "mean edge length must be > 0 mm, got " << p.h);
  const double ratio = p.target_cv_across_mm_per_ms / p.target_cv_mm_per_ms;
  if (p.mesh == CalibrationMesh::kuhn_cable) {
    CableParams cp;
    cp.h = cable_cell_for_mean_edge(p.h);
    cp.ep = p.ep;
    R.mesh_tets = 6L * std::max(3L, std::lround(std::max(20 * cp.h, 20.0) / cp.h));
    R.mesh_mean_edge_mm = p.h;
    // Along the fibre the cable's front sees D = d0; across it D = d0 r. The two are independent
    // 1D problems: d0 first, then r = D_across / d0.
    cp.across = false;
    cp.ep.conductivity.r = 1.0;
    R.d0 = solve_diffusivity(
        [&](double D) {
          cp.ep.conductivity.d0 = D;
          return measure_cable_cv(cp);
        },
        R.d0_analytic, 1e3 * R.d0_analytic, p.target_cv_mm_per_ms, p.rel_tol, p.max_iterations, R.iterations,
        R.cv_along, "target_cv", p.h);
    cp.ep.conductivity.d0 = R.d0;
    cp.across = true;
    if (p.target_cv_across_mm_per_ms > 0) {
      const double D = solve_diffusivity(
          [&](double Dx) {
            cp.ep.conductivity.r = Dx / R.d0;
            return measure_cable_cv(cp);
          },
          R.d0 * ratio * ratio, R.d0, p.target_cv_across_mm_per_ms, p.rel_tol, p.max_iterations, R.iterations,
          R.cv_across, "target_cv_across", p.h);
      R.r = D / R.d0;
    } else {
      R.r = p.ep.conductivity.r;
      cp.ep.conductivity.r = R.r;
      const CableMeasurement m = measure_cable_cv(cp);
      R.cv_across = m.blocked ? 0.0 : m.cv_mm_per_ms;
      ++R.iterations;
    }
    R.wall_ms = watch.elapsed_ms();
    return R;
  }

  // Unstructured slab: fronts along x, the fibres along x (along) or y (across). On such tets
  // each velocity depends on both diffusivities (the along-fibre one leaks into the front across
  // the fibres, see the header), so the two 1D searches alternate (Gauss-Seidel) until a round
  // accepts both start values: the last values measured then meet both targets.
  // Slab realisations differ by +-3 % across at 4 mm: p.slabs of them (sides 14 h, 15 h, ...: each
  // its own Mesh_3 realisation), every velocity averaged over them.
  std::vector<Slab> slabs;
  for (int k = 0; k < std::max(1, p.slabs); ++k) {
    SlabParams sp;
    sp.mean_edge_mm = p.h;
    sp.seed = p.slab_seed;
    sp.size_mm = p.slab_size_mm.minCoeff() > 0 ? p.slab_size_mm : slab_size_for_mean_edge(p.h);
    sp.size_mm.x() *= 1.0 + k / 14.0;
    sp.size_mm.y() *= 1.0 + k / 14.0;
    slabs.push_back(unstructured_slab(sp));
    const Slab& slab = slabs.back();
    R.mesh_tets += slab.mesh.tet_count();
    R.mesh_mean_edge_mm += slab.mean_edge_mm / std::max(1, p.slabs);
    PROHEART_DEBUG("cv calibration: slab " << slab.size_mm.transpose() << " mm, " << slab.mesh.tet_count()
                                           << " tets, mean edge " << slab.mean_edge_mm << " mm (cell size "
                                           << slab.cell_size_mm << " mm, " << slab.meshings << " meshings) at "
                                           << watch.elapsed_ms() << " ms");
  }
  MonodomainParams ep = p.ep;
  ep.conductivity.tet_scale.clear();
  // One velocity = the mean over the slabs, the in-plane front directions (x, y) and, across, the
  // two transverse fibre directions (in the plane, through the thickness): one slab's fronts
  // differ by +-3 % from one to another (measured, see the header).
  auto measure = [&](double d0, double r, bool across) {
    ep.conductivity.d0 = d0;
    ep.conductivity.r = r;
    struct Run {
      Vec3 fibre, front;
    };
    const std::vector<Run> runs =
        across ? std::vector<Run>{{Vec3::UnitY(), Vec3::UnitX()}, {Vec3::UnitZ(), Vec3::UnitX()},
                                  {Vec3::UnitX(), Vec3::UnitY()}, {Vec3::UnitZ(), Vec3::UnitY()}}
               : std::vector<Run>{{Vec3::UnitX(), Vec3::UnitX()}, {Vec3::UnitY(), Vec3::UnitY()}};
    const double n = static_cast<double>(runs.size() * slabs.size());
    CableMeasurement mean;
    for (const Slab& slab : slabs)
      for (const Run& run : runs) {
        ep.conductivity.fibres.resize(slab.mesh.tet_count(), 3);
        for (Eigen::Index t = 0; t < slab.mesh.tet_count(); ++t) ep.conductivity.fibres.row(t) = run.fibre.transpose();
        PlanarFrontParams fp;
        fp.axis = run.front;
        const CableMeasurement m = measure_planar_front_cv(slab.mesh, ep, fp);
        mean.front_ms += m.front_ms;
        if (m.blocked) {
          mean.blocked = true;
          mean.cv_mm_per_ms = 0;
          return mean;
        }
        mean.cv_mm_per_ms += m.cv_mm_per_ms / n;
      }
    return mean;
  };
  double d0 = R.d0_analytic;
  double r = p.target_cv_across_mm_per_ms > 0 ? ratio * ratio : p.ep.conductivity.r;
  for (int round = 0; round < 6; ++round) {
    const int before = R.iterations;
    d0 = solve_diffusivity([&](double D) { return measure(D, r, false); }, d0, 1e3 * R.d0_analytic,
                           p.target_cv_mm_per_ms, p.rel_tol, p.max_iterations, R.iterations, R.cv_along,
                           "target_cv", p.h);
    const bool along_kept = R.iterations == before + 1;
    if (p.target_cv_across_mm_per_ms > 0) {
      const int mid = R.iterations;
      const double Dx = solve_diffusivity([&](double D) { return measure(d0, D / d0, true); }, d0 * r, d0,
                                          p.target_cv_across_mm_per_ms, p.rel_tol, p.max_iterations, R.iterations,
                                          R.cv_across, "target_cv_across", p.h);
      r = Dx / d0;
      if (along_kept && R.iterations == mid + 1) break;
    } else {
      const CableMeasurement m = measure(d0, r, true);
      R.cv_across = m.blocked ? 0.0 : m.cv_mm_per_ms;
      ++R.iterations;
      if (along_kept) break;
    }
  }
  R.d0 = d0;
  R.r = r;
  R.wall_ms = watch.elapsed_ms();
  return R;
}

}  // namespace proheart
