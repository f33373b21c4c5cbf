// Times proheart::marching_cubes on a float NIfTI image, excluding I/O.
//
//   bench_marching_cubes_driver volume.nii ISO [REPEATS] [OUT.obj]
//
// Prints one JSON line: {"seconds": best kernel time over REPEATS runs, "vertices": .., "triangles": ..,
// "closed": .., "manifold": .., "area": mm^2, "volume": mm^3}. With OUT.obj, writes the surface.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "image/image_io.h"
#include "surface/marching_cubes.h"
#include "surface/surface_io.h"
#include "surface/surface_measures.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s volume.nii ISO [REPEATS] [OUT.obj]\n", argv[0]);
    return 2;
  }
  try {
    const auto img = proheart::read_image<float>(argv[1]);
    const double iso = std::atof(argv[2]);
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 3;
    double best = 1e300;
    proheart::TriMesh m;
    for (int r = 0; r < repeats; ++r) {
      m = proheart::TriMesh{};
      const auto t0 = std::chrono::steady_clock::now();
      m = proheart::marching_cubes(img, iso);
      const auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
    }
    const auto topo = proheart::check_topology(m);
    if (argc > 4) proheart::write_surface(m, argv[4]);
    std::printf(
        "{\"seconds\": %.6f, \"vertices\": %ld, \"triangles\": %ld, \"closed\": %s, \"manifold\": %s, "
        "\"oriented\": %s, \"euler\": %d, \"area\": %.6f, \"volume\": %.6f}\n",
        best, static_cast<long>(m.vertex_count()), static_cast<long>(m.face_count()), topo.closed ? "true" : "false",
        topo.manifold ? "true" : "false", topo.oriented ? "true" : "false", topo.euler, proheart::surface_area(m),
        proheart::signed_volume(m));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
