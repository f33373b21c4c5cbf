// Electrophysiology benchmark: scheme x time step -> wall time and RMS activation-time error
// (ms) against a converged reference run (RK4, small step) on the same ~40k-tet mesh, for one
// full beat (activation and repolarisation), plus the eikonal's time and error, and the seed's
// configuration (RK4 at 5e-4 model units) timed on a short run and extrapolated.
// Built and run by scripts/bench/bench_ep.sh; writes the markdown table to argv[1].
//
// Mesh: a slab of 60 x 60 x 14 mm, h = 2 mm (30 x 30 x 7 cells, 37,800 tets, 8,928 nodes): the
// node count and edge length of a ~40k-tet biventricular mesh. Fibres rotate through the wall
// (z) from -60 to +60 degrees in the xy-plane, as in the myocardium. Three "endocardial" sites
// on z = 0 (two at 0 ms, one at 5 ms). ms/unit from APD 300 ms; d0 and r calibrated on a cable of
// h = 2 mm for 0.6 mm/ms along and 0.3 mm/ms across fibres (Strang, dt 0.05 ms).

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "core/log.h"
#include "ep/cv_calibration.h"
#include "ep/eikonal.h"
#include "ep/monodomain.h"
#include "ep/sites.h"
#include "tetmesh/structured.h"

using namespace proheart;

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : "ep.md";
  const std::string machine = argc > 2 ? argv[2] : "";
  set_log_level(LogLevel::warn);
  StructuredBoxParams bp;
  bp.cells = Vec3i(30, 30, 7);
  bp.spacing = Vec3(2, 2, 2);
  const TetMesh mesh = structured_box(bp);
  Points fib(mesh.tet_count(), 3);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) {
    double z = 0;
    for (int a = 0; a < 4; ++a) z += mesh.points(mesh.tets(t, a), 2) / 4;
    const double ang = (-60.0 + 120.0 * z / 14.0) * M_PI / 180;
    fib.row(t) << std::cos(ang), std::sin(ang), 0;
  }
  MonodomainParams base;
  base.units.ms_per_unit = ms_per_unit_for_apd(base.model, 300.0);
  base.conductivity.r = 0.25;
  CvCalibrationParams cp;
  cp.h = 2.0;
  cp.target_cv_mm_per_ms = 0.6;
  cp.target_cv_across_mm_per_ms = 0;  // 0.3 mm/ms across is out of reach at h = 2 mm: keep r
  cp.ep = base;
  cp.ep.scheme = EpScheme::strang;
  cp.ep.dt_ms = 0.05;
  const auto cal = calibrate_conduction(cp);
  base.conductivity.d0 = cal.d0;
  base.conductivity.r = cal.r;
  base.conductivity.fibres = fib;
  std::vector<Stimulus> stim;
  const Vec3 sites[3] = {{16, 16, 0}, {44, 40, 0}, {20, 46, 0}};
  const double onset[3] = {0, 0, 5};
  for (int s = 0; s < 3; ++s) {
    Stimulus S;
    S.name = "site" + std::to_string(s);
    S.nodes = nodes_in_sphere(mesh.points, sites[s], 4.0);
    S.onset_ms = onset[s];
    S.duration_ms = 4;
    stim.push_back(S);
  }
  EpRunSettings rs;
  rs.duration_ms = 450;
  rs.stimuli = stim;

  auto run = [&](EpScheme s, double dt, EpResult* res, double* setup_ms) {
    MonodomainParams p = base;
    p.scheme = s;
    p.dt_ms = dt;
    Stopwatch w;
    MonodomainSolver solver(mesh, p, "bench slab");
    *setup_ms = w.elapsed_ms();
    *res = solver.run(rs);
    return solver.stable_dt_ms(EpScheme::rk4);
  };
  std::ostringstream md;
  EpResult ref;
  double setup = 0;
  const double rk4_bound = run(EpScheme::rk4, 0.04, &ref, &setup);
  double tmax = 0;
  long act = 0;
  for (double t : ref.activation_ms)
    if (t >= 0) { tmax = std::max(tmax, t); ++act; }
  std::fprintf(stderr, "reference rk4 dt 0.04 ms: %.1f s, activation %.1f ms, %ld/%ld nodes\n", ref.wall_ms / 1000, tmax,
               act, static_cast<long>(mesh.point_count()));
  md << "# Electrophysiology benchmark (`scripts/bench/bench_ep.sh`)\n\n" << machine << "\n\n"
     << "Mesh: **slab** 60 x 60 x 14 mm, h = 2 mm, " << mesh.tet_count() << " tets, " << mesh.point_count()
     << " nodes (no biventricular mesh with fibres and tags was available to this benchmark: the slab has the node count and"
     << " edge length of a ~40k-tet heart), fibres rotating -60..+60 deg through the wall, 3 sites.\n"
     << "Model: the seed's simplified Aliev-Panfilov, " << base.units.ms_per_unit << " ms/unit (APD50 300 ms), d0 "
     << cal.d0 << " mm^2/unit, r " << cal.r << " (d0 calibrated on a 2 mm cable for 0.6 mm/ms along, measured "
     << cal.cv_along << "; across the cable gives " << cal.cv_across
     << " mm/ms with r kept: a 0.3 mm/ms transverse target is out of reach at h = 2 mm; analytic d0 "
     << cal.d0_analytic << ").\n"
     << "One full beat: 450 ms (activation and repolarisation). Reference: RK4, dt 0.04 ms (" << ref.wall_ms / 1000
     << " s); total activation time " << tmax << " ms. RK4 stability bound on this mesh: " << rk4_bound << " ms.\n"
     << "Error = RMS over nodes of activation time minus the reference's (ms); APD error likewise.\n\n"
     << "| scheme | dt (ms) | setup (s) | stepping (s) | total (s) | RMS act. error (ms) | max act. error (ms) | RMS APD error (ms) |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  struct Case { EpScheme s; double dt; };
  std::vector<Case> cases = {{EpScheme::rk4, 0.1}, {EpScheme::rk4, 0.9 * rk4_bound}, {EpScheme::forward_euler, 0.1},
                             {EpScheme::forward_euler, 0.9 * 2.0 / 2.785 * rk4_bound},
                             {EpScheme::semi_implicit, 0.05}, {EpScheme::semi_implicit, 0.1}, {EpScheme::semi_implicit, 0.25},
                             {EpScheme::semi_implicit, 0.45}, {EpScheme::strang, 0.1}, {EpScheme::strang, 0.25},
                             {EpScheme::strang, 0.5}, {EpScheme::strang, 1.0}};
  for (const auto& c : cases) {
    EpResult r;
    double su = 0;
    Stopwatch w;
    run(c.s, c.dt, &r, &su);
    const double total = w.elapsed_ms();
    long n = 0;
    const double rms = rms_difference_ms(r.activation_ms, ref.activation_ms, &n);
    double mx = 0;
    for (std::size_t i = 0; i < r.activation_ms.size(); ++i)
      if (r.activation_ms[i] >= 0 && ref.activation_ms[i] >= 0) mx = std::max(mx, std::abs(r.activation_ms[i] - ref.activation_ms[i]));
    const double apd = rms_difference_ms(r.apd_ms, ref.apd_ms);
    char line[300];
    std::snprintf(line, sizeof line, "| %s | %.3f | %.2f | %.2f | %.2f | %.3f | %.3f | %.2f |%s\n", scheme_name(c.s).c_str(), c.dt,
                  su / 1000, r.wall_ms / 1000, total / 1000, rms, mx, apd,
                  n != static_cast<long>(mesh.point_count()) ? " (not all nodes activated)" : "");
    md << line;
    std::fprintf(stderr, "%s", line);
  }
  // Eikonal with the target velocities, from the reference's activation of the stimulated nodes.
  EikonalParams ep;
  ep.cv_mm_per_ms = cal.cv_along;
  ep.r = cal.cv_across > 0 ? (cal.cv_across / cal.cv_along) * (cal.cv_across / cal.cv_along) : 0.25;
  ep.fibres = fib;
  for (const auto& s : stim) ep.sources.push_back({s.nodes, s.onset_ms});
  Stopwatch we;
  const auto ek = eikonal_activation(mesh, ep);
  const double ek_total = we.elapsed_ms();
  const double ek_rms = rms_difference_ms(ek.activation_ms, ref.activation_ms);
  char line[300];
  std::snprintf(line, sizeof line, "| eikonal (fast marching) | - | - | %.3f | %.3f | %.3f | - | - |\n", ek.wall_ms / 1000,
                ek_total / 1000, ek_rms);
  md << line;
  // The seed's configuration: RK4 at 5e-4 model units, timed over 10 ms and extrapolated.
  {
    MonodomainParams p = base;
    p.scheme = EpScheme::rk4;
    p.dt_ms = 5e-4 * base.units.ms_per_unit;
    MonodomainSolver solver(mesh, p, "bench slab");
    EpRunSettings s10 = rs;
    s10.duration_ms = 10;
    const auto r = solver.run(s10);
    const double full = r.wall_ms * 450.0 / 10.0;
    std::snprintf(line, sizeof line, "| rk4, the seed's dt = 5e-4 units | %.4f | - | %.0f (extrapolated from 10 ms) | - | - | - | - |\n",
                  p.dt_ms, full / 1000);
    md << line;
  }
  md << "\nGoals: one full beat < 5 s with RMS activation error < 2 ms; eikonal < 0.2 s. No EP peer is packaged in Debian "
        "(openCARP, Chaste are not), so the peer here is the seed's own configuration (RK4 at dt = 5e-4 units).\n";
  std::ofstream(out) << md.str();
  std::cout << md.str();
  return 0;
}
