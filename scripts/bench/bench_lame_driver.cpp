// Lamé's thick-walled sphere under internal pressure with proheart's P1 elasticity
// (scripts/bench/bench_lame.py runs it, and FEniCS on the same mesh file).
//
//   bench_lame_driver mesh A B H OUT.mesh
//       Meshes the hollow sphere a < r < b (mm) with CGAL (two level-4 icospheres, facet and
//       cell size H mm, as tests/fem/test_elasticity.cpp does) and writes a medit .mesh.
//       Prints {"nodes", "tets", "mean_edge_mm", "seconds"}.
//   bench_lame_driver solve IN.mesh A B E NU P REPEATS OUT_U.bin
//       Assembly (P1 geometry, stiffness, pressure loads on r < (a+b)/2) + factor + solve with
//       the six rigid-mode constraints (solve_free_body), best wall time of REPEATS; writes u
//       (3N doubles, interleaved, mm) to OUT_U.bin. Also times CorotationalElasticity's
//       internal_forces at that u (best of 20 calls). Prints one JSON line.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "analytic_surfaces.h"
#include "fem/elasticity.h"
#include "tetmesh/medit_io.h"
#include "tetmesh/quality.h"
#include "tetmesh/tetrahedralize.h"

namespace {

using namespace proheart;
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

int mesh_main(double a, double b, double h, const char* out) {
  const auto t0 = Clock::now();
  TetCriteria c;
  c.facet_size_mm = h;
  c.cell_size_mm = h;
  c.facet_distance_mm = 0.05 * h;
  const TetMesh m = tetrahedralize_surface(test::join(test::sphere(4, b), test::sphere(4, a)), c);
  const double s = since(t0);
  write_medit(out, m);
  std::printf("{\"nodes\": %ld, \"tets\": %ld, \"mean_edge_mm\": %.4f, \"seconds\": %.3f}\n",
              static_cast<long>(m.point_count()), static_cast<long>(m.tet_count()), tet_quality(m).mean_edge_mm, s);
  return 0;
}

int solve_main(const char* in, double a, double b, double E, double nu, double p, int repeats, const char* out) {
  const TetMesh mesh = read_medit(in);
  Eigen::VectorXd u;
  double best = 1e300, best_asm = 0, residual = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    const P1Geometry geo = p1_geometry(mesh);
    ElasticityParams params;
    params.material = isotropic_material(E, nu);
    const SparseMatrix K = elastic_stiffness(mesh, geo, params);
    const Triangles B = boundary_faces(mesh);
    Triangles cavity(B.rows(), 3);
    Eigen::Index k = 0;
    for (Eigen::Index f = 0; f < B.rows(); ++f) {
      const Vec3 c = (mesh.points.row(B(f, 0)) + mesh.points.row(B(f, 1)) + mesh.points.row(B(f, 2))) / 3.0;
      if (c.norm() < 0.5 * (a + b)) cavity.row(k++) << B(f, 0), B(f, 2), B(f, 1);  // out of the cavity
    }
    cavity.conservativeResize(k, 3);
    Eigen::VectorXd F = Eigen::VectorXd::Zero(3 * mesh.point_count());
    add_pressure_forces(mesh.points, cavity, p, F);
    const double t_asm = since(t0);
    u = solve_free_body(mesh, geo, K, F, &residual);
    const double t = since(t0);
    if (t < best) best = t, best_asm = t_asm;
  }
  // Error against u_r(r) (relative lumped-mass L2 of the radial component).
  const P1Geometry geo = p1_geometry(mesh);
  const Eigen::VectorXd m = lumped_mass(mesh, geo);
  double er = 0, nr = 0;
  for (Eigen::Index i = 0; i < mesh.point_count(); ++i) {
    const Vec3 x = mesh.points.row(i).transpose();
    const double r = x.norm();
    const double ue = p * a * a * a / (E * (b * b * b - a * a * a)) * ((1 - 2 * nu) * r + (1 + nu) * b * b * b / (2 * r * r));
    er += m[i] * std::pow(u.segment<3>(3 * i).dot(x / r) - ue, 2);
    nr += m[i] * ue * ue;
  }
  // Corotational forces at the solution (the per-step kernel of the mechanics).
  ElasticityParams params;
  params.material = isotropic_material(E, nu);
  const CorotationalElasticity corot(mesh, geo, params);
  Eigen::VectorXd f;
  std::vector<Mat3> R;
  double best_corot = 1e300;
  for (int r = 0; r < 20; ++r) {
    const auto t0 = Clock::now();
    corot.internal_forces(u, f, R);
    best_corot = std::min(best_corot, since(t0));
  }
  std::FILE* fo = std::fopen(out, "wb");
  if (!fo || std::fwrite(u.data(), sizeof(double), static_cast<std::size_t>(u.size()), fo) != static_cast<std::size_t>(u.size())) {
    std::fprintf(stderr, "cannot write %s\n", out);
    return 1;
  }
  std::fclose(fo);
  std::printf("{\"nodes\": %ld, \"tets\": %ld, \"seconds\": %.4f, \"assembly_seconds\": %.4f, "
              "\"radial_error\": %.6e, \"residual\": %.3e, \"corotational_forces_ms\": %.3f}\n",
              static_cast<long>(mesh.point_count()), static_cast<long>(mesh.tet_count()), best, best_asm,
              std::sqrt(er / nr), residual, 1e3 * best_corot);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "mesh" && argc == 6) return mesh_main(std::atof(argv[2]), std::atof(argv[3]), std::atof(argv[4]), argv[5]);
    if (mode == "solve" && argc == 10)
      return solve_main(argv[2], std::atof(argv[3]), std::atof(argv[4]), std::atof(argv[5]), std::atof(argv[6]),
                        std::atof(argv[7]), std::atoi(argv[8]), argv[9]);
    std::fprintf(stderr,
                 "usage: %s mesh A B H OUT.mesh\n       %s solve IN.mesh A B E NU P REPEATS OUT_U.bin\n",
                 argv[0], argv[0]);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_lame_driver: %s\n", e.what());
    return 1;
  }
}
