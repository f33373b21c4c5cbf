// Conduction velocity on the meshes users make (scripts/bench/bench_cv.sh): planar fronts on
// slabs meshed by mesh-from-image, with d0 and r calibrated as simulate-heart calibrates them for
// the default scene (0.6 / 0.3 mm/ms along / across, Strang at dt 0.5 ms, APD 300 ms), on Kuhn
// cables (the default calibration) or on an unstructured slab (calibration_mesh slab), and the velocities
// the fronts then run at along and across the fibres.
//
//   bench_cv slab-image OUT.nii.gz LX LY LZ ANGLE_DEG
//       a label image (1 mm voxels, label 1) of the box LX x LY x LZ mm rotated by ANGLE_DEG about z
//   bench_cv measure MODEL.h5 ANGLE_DEG [cable|slab ...]
//       the model (mesh-from-image of such an image): fibres along the box's first axis
//       a = (cos, sin, 0); along: fronts from the two faces normal to a (their mean); across:
//       fibres still along a, fronts from the two faces normal to b = (-sin, cos, 0). One CSV line per calibration mesh:
//       mean_edge_mm,tets,angle_deg,calibration,calibration_tets,d0,r,calibration_s,runs,cv_along,cv_across
//   bench_cv slab-noise H LX LY LZ D0 R
//       one calibration slab (mean edge H, box LX x LY x LZ mm) at fixed d0, r: the velocities of
//       fronts along +x and -x with the fibres along x, y and z (the spread the calibration
//       averages over, ep/cv_calibration.h)

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/log.h"
#include "ep/cv_calibration.h"
#include "ep/scene.h"
#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "phantom/box_phantom.h"
#include "tetmesh/quality.h"

using namespace proheart;

namespace {

constexpr double kPi = 3.14159265358979323846;

int slab_image(const std::string& out, double lx, double ly, double lz, double angle_deg) {
  write_image(box_labels(Vec3(lx, ly, lz), angle_deg), out);
  return 0;
}

int measure(const std::string& model_path, double angle_deg, std::vector<std::string> modes) {
  if (modes.empty()) modes = {"cable", "slab"};
  const HeartModel model = read_heart_model(model_path);
  const TetMesh& mesh = model.mesh;
  const double c = std::cos(angle_deg * kPi / 180), s = std::sin(angle_deg * kPi / 180);
  const Vec3 a(c, s, 0), b(-s, c, 0);
  Points fibres(mesh.tet_count(), 3);
  for (Eigen::Index t = 0; t < mesh.tet_count(); ++t) fibres.row(t) = a.transpose();
  const double h = tet_quality(mesh).mean_edge_mm;
  for (const std::string& mode : modes) {
    const nlohmann::json scene = {{"default_sites", false}, {"stimuli", {{{"nodes", {0}}}}}, {"calibration_mesh", mode}};
    const EpScene sc = parse_ep_scene(scene, "bench scene");
    const EpSetup setup = build_ep_setup(sc, mesh, {}, {}, fibres, model_path);
    MonodomainParams mp = setup.monodomain;
    // The slab's velocity along an axis: the mean of the fronts from the two opposite faces.
    auto both_ways = [&](const Vec3& axis) {
      CableMeasurement m;
      for (double sign : {1.0, -1.0}) {
        PlanarFrontParams fp;
        fp.axis = sign * axis;
        const CableMeasurement one = measure_planar_front_cv(mesh, mp, fp);
        m.blocked = m.blocked || one.blocked;
        m.cv_mm_per_ms += 0.5 * one.cv_mm_per_ms;
      }
      return m;
    };
    const CableMeasurement ma = both_ways(a), mx = both_ways(b);
    const auto& cal = *setup.calibration;
    std::printf("%.3f,%ld,%.1f,%s,%ld,%.5f,%.5f,%.3f,%d,%.4f,%.4f\n", h, static_cast<long>(mesh.tet_count()), angle_deg,
                mode.c_str(), cal.mesh_tets, cal.d0, cal.r, cal.wall_ms / 1000, cal.iterations, ma.blocked ? 0.0 : ma.cv_mm_per_ms,
                mx.blocked ? 0.0 : mx.cv_mm_per_ms);
    std::fflush(stdout);
  }
  return 0;
}

// One calibration slab (unstructured_slab of mean edge h, box size) and fixed d0, r: the front
// speeds of its 6 set-ups (fibres x, y, z; fronts +x, -x), to see how much they vary.
int slab_noise(double h, const Vec3& size, double d0, double r) {
  Stopwatch w;
  SlabParams sp;
  sp.mean_edge_mm = h;
  sp.size_mm = size;
  const Slab slab = unstructured_slab(sp);
  const double t_mesh = w.elapsed_ms();
  MonodomainParams ep;
  ep.units.ms_per_unit = ms_per_unit_for_apd(ep.model, 300);
  ep.scheme = EpScheme::strang;
  ep.dt_ms = 0.5;
  ep.conductivity.d0 = d0;
  ep.conductivity.r = r;
  std::printf("slab %ld tets, mean edge %.3f, cell %.3f, (V/N)^1/3 %.3f, meshed in %.0f ms:", static_cast<long>(slab.mesh.tet_count()), slab.mean_edge_mm,
              slab.cell_size_mm, std::cbrt(size.prod() / slab.mesh.point_count()), t_mesh);
  for (int k = 0; k < 6; ++k) {
    const Vec3 f = k < 2 ? Vec3::UnitX() : k < 4 ? Vec3::UnitY() : Vec3::UnitZ();
    ep.conductivity.fibres = Points(slab.mesh.tet_count(), 3);
    for (Eigen::Index t = 0; t < slab.mesh.tet_count(); ++t) ep.conductivity.fibres.row(t) = f.transpose();
    PlanarFrontParams fp;
    fp.axis = (k % 2 ? -1.0 : 1.0) * Vec3::UnitX();
    Stopwatch w2;
    const auto m = measure_planar_front_cv(slab.mesh, ep, fp);
    std::printf(" %.4f (%.0f ms)", m.cv_mm_per_ms, w2.elapsed_ms());
  }
  std::printf("\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  set_log_level(LogLevel::warn);
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "slab-image" && argc == 7)
      return slab_image(argv[2], std::stod(argv[3]), std::stod(argv[4]), std::stod(argv[5]), std::stod(argv[6]));
    if (cmd == "slab-noise" && argc == 8)
      return slab_noise(std::stod(argv[2]), Vec3(std::stod(argv[3]), std::stod(argv[4]), std::stod(argv[5])),
                        std::stod(argv[6]), std::stod(argv[7]));
    if (cmd == "measure" && argc >= 4) return measure(argv[2], std::stod(argv[3]), {argv + 4, argv + argc});
  } catch (const std::exception& e) {
    std::cerr << "bench_cv: " << e.what() << '\n';
    return 1;
  }
  std::cerr << "usage: bench_cv slab-image OUT.nii.gz LX LY LZ ANGLE_DEG\n"
               "       bench_cv measure MODEL.h5 ANGLE_DEG [cable|slab ...]\n"
               "       bench_cv slab-noise H LX LY LZ D0 R\n";
  return 2;
}
