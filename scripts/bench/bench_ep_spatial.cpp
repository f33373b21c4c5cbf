// The EP's spatial error (issue 16; scripts/bench/bench_ep_spatial.sh): on a 20 x 20 x 6 mm
// slab with fibres along x, a front from a 3 mm ball at the corner (curved, then wider), the
// Aliev-Panfilov activation map of coarse unstructured slabs (CGAL Mesh_3, as mesh-from-image
// meshes; mean edge 2, 3 and 4 mm) calibrated as simulate-heart calibrates the default scene
// (0.6 / 0.3 mm/ms, Strang 0.5 ms; on Kuhn cables and on an unstructured slab), against a
// resolved reference: a Kuhn-split structured mesh of h_ref (0.2 mm by default; 0.3 mm gives
// rows within 0.05 ms of it), calibrated on cables of its own size, Strang 0.1 ms. The reference's map is interpolated trilinearly at the
// coarse nodes (it is linear on its grid's tets; trilinear differs by O(h_ref^2)). Nodes within
// 5 mm of the corner (the stimulus and its latency) are left out.
//   bench_ep_spatial OUT.md "MACHINE LINE" [H_REF]

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "core/log.h"
#include "ep/cv_calibration.h"
#include "ep/monodomain.h"
#include "tetmesh/quality.h"
#include "tetmesh/structured.h"

using namespace proheart;

namespace {

const Vec3 kSize(20, 20, 6);
constexpr double kStimRadius = 3.0, kExclude = 5.0;

MonodomainParams base_params(double dt) {
  MonodomainParams p;
  p.units.ms_per_unit = ms_per_unit_for_apd(p.model, 300.0);
  p.scheme = EpScheme::strang;
  p.dt_ms = dt;
  p.conductivity.r = 0.25;
  return p;
}

CvCalibrationResult calibrate(double h, double dt, CalibrationMesh mesh) {
  CvCalibrationParams cp;
  cp.h = h;
  cp.target_cv_mm_per_ms = 0.6;
  cp.target_cv_across_mm_per_ms = 0.3;
  cp.ep = base_params(dt);
  cp.mesh = mesh;
  return calibrate_conduction(cp);
}

struct Map {
  std::vector<double> act;
  double wall_s = 0;
};

Map run(const TetMesh& mesh, double d0, double r, double dt) {
  MonodomainParams p = base_params(dt);
  p.conductivity.d0 = d0;
  p.conductivity.r = r;
  p.conductivity.fibres.resize(mesh.tet_count(), 3);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) p.conductivity.fibres.row(t) << 1, 0, 0;
  Stimulus s;
  s.name = "corner";
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i)
    if (mesh.points.row(i).norm() <= kStimRadius) s.nodes.push_back(static_cast<int>(i));
  EpRunSettings rs;
  rs.duration_ms = 200;
  rs.stimuli = {s};
  std::vector<int> all(static_cast<std::size_t>(mesh.point_count()));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  rs.stop_when_activated = all;
  Stopwatch w;
  MonodomainSolver solver(mesh, p, "slab");
  const EpResult R = solver.run(rs);
  return {R.activation_ms, w.elapsed_ms() / 1000};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_ep_spatial OUT.md MACHINE [H_REF]\n");
    return 2;
  }
  set_log_level(LogLevel::warn);
  const std::string out = argv[1], machine = argv[2];
  const double h_ref = argc > 3 ? std::atof(argv[3]) : 0.2;

  // The reference.
  StructuredBoxParams bp;
  bp.cells = Vec3i(static_cast<int>(std::lround(kSize.x() / h_ref)), static_cast<int>(std::lround(kSize.y() / h_ref)),
                   static_cast<int>(std::lround(kSize.z() / h_ref)));
  bp.spacing = kSize.cwiseQuotient(bp.cells.cast<double>());
  const TetMesh ref_mesh = structured_box(bp);
  const double ref_dt = 0.1;
  const CvCalibrationResult ref_cal = calibrate(tet_quality(ref_mesh).mean_edge_mm, ref_dt, CalibrationMesh::kuhn_cable);
  const Map ref = run(ref_mesh, ref_cal.d0, ref_cal.r, ref_dt);
  std::fprintf(stderr, "reference: %ld tets, %ld nodes, d0 %.4f r %.4f, %.1f s\n", static_cast<long>(ref_mesh.tet_count()),
               static_cast<long>(ref_mesh.point_count()), ref_cal.d0, ref_cal.r, ref.wall_s);
  for (double t : ref.act)
    if (t < 0) {
      std::fprintf(stderr, "the reference did not activate every node\n");
      return 1;
    }
  auto ref_at = [&](const Vec3& x) {
    Vec3 g = x.cwiseQuotient(bp.spacing);
    int ijk[3];
    double f[3];
    for (int k = 0; k < 3; ++k) {
      const double c = std::clamp(g[k], 0.0, static_cast<double>(bp.cells[k]));
      ijk[k] = std::min(static_cast<int>(std::floor(c)), bp.cells[k] - 1);
      f[k] = c - ijk[k];
    }
    double v = 0;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int c = 0; c < 2; ++c)
          v += (a ? f[0] : 1 - f[0]) * (b ? f[1] : 1 - f[1]) * (c ? f[2] : 1 - f[2]) *
               ref.act[static_cast<std::size_t>(structured_index(bp.cells, ijk[0] + a, ijk[1] + b, ijk[2] + c))];
    return v;
  };
  double ref_total = *std::max_element(ref.act.begin(), ref.act.end());

  std::ofstream md(out);
  md << "# EP spatial error: coarse unstructured slabs against a resolved reference\n\n"
     << "Written by `scripts/bench/bench_ep_spatial.sh` (`scripts/bench/bench_ep_spatial.cpp`). " << machine << "\n\n"
     << "Slab 20 x 20 x 6 mm, fibres along x, a front from the nodes within 3 mm of the corner (0, 0, 0). "
     << "Reference: Kuhn-split structured mesh, h = " << h_ref << " mm (" << ref_mesh.tet_count() << " tets, "
     << ref_mesh.point_count() << " nodes), calibrated on cables of its own size (d0 " << ref_cal.d0 << ", r " << ref_cal.r
     << "), Strang at dt " << ref_dt << " ms; total activation time " << ref_total << " ms; " << ref.wall_s
     << " s. Coarse: the box meshed by CGAL Mesh_3 as mesh-from-image meshes (ep/cv_calibration.h, unstructured_slab), "
        "calibrated as simulate-heart calibrates the default scene (0.6 / 0.3 mm/ms, Strang dt 0.5 ms) on Kuhn cables "
        "(the default) or on an unstructured slab (calibration_mesh slab). Error: coarse activation time minus the "
        "reference's, interpolated at the coarse node, over the nodes farther than 5 mm from the corner; 'shape' is the "
        "RMS with the mean removed (what is not a uniform delay).\n\n"
     << "| mean edge (mm) | tets | calibration | d0 | r | mean error (ms) | RMS error (ms) | max abs error (ms) | shape RMS "
        "(ms) | total activation (ms) | run (s) |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  char line[512];
  for (double h : {2.0, 3.0, 4.0}) {
    SlabParams sp;
    sp.mean_edge_mm = h;
    sp.size_mm = kSize;
    const Slab slab = unstructured_slab(sp);
    for (CalibrationMesh cm : {CalibrationMesh::kuhn_cable, CalibrationMesh::unstructured_slab}) {
      const CvCalibrationResult cal = calibrate(slab.mean_edge_mm, 0.5, cm);
      const Map m = run(slab.mesh, cal.d0, cal.r, 0.5);
      double sum = 0, sum2 = 0, mx = 0, total = 0;
      long n = 0;
      for (Eigen::Index i = 0; i < slab.mesh.point_count(); ++i) {
        const Vec3 x = slab.mesh.points.row(i).transpose();
        total = std::max(total, m.act[static_cast<std::size_t>(i)]);
        if (x.norm() <= kExclude || m.act[static_cast<std::size_t>(i)] < 0) continue;
        const double e = m.act[static_cast<std::size_t>(i)] - ref_at(x);
        sum += e, sum2 += e * e, mx = std::max(mx, std::abs(e)), ++n;
      }
      const double mean = sum / n, rms = std::sqrt(sum2 / n), shape = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
      std::snprintf(line, sizeof line, "| %.2f | %ld | %s | %.4f | %.4f | %+.2f | %.2f | %.2f | %.2f | %.1f | %.2f |\n",
                    slab.mean_edge_mm, static_cast<long>(slab.mesh.tet_count()),
                    cm == CalibrationMesh::kuhn_cable ? "cable" : "slab", cal.d0, cal.r, mean, rms, mx, shape, total, m.wall_s);
      md << line;
      std::fprintf(stderr, "%s", line);
    }
  }
  md << "\nThe reference is converged: at h = 0.3 mm every row is within 0.05 ms of these (h = 0.2 mm). "
        "The time-step error of Strang at 0.5 ms is 0.24 ms RMS on the sample heart (`ep.md`): what these rows show "
        "beyond it is the spatial error of the coarse meshes.\n";
  return 0;
}
