// Driver of scripts/bench/bench_morphology.py: times proheart's exact Euclidean distance
// transform and ball erosion (lib/image) on a mask file, single-threaded, and writes the results
// so the script can compare them with scipy.ndimage on the same input.
//
//   bench_morphology_driver MASK.nii OUTDIR REPEAT R1 [R2 ...]
//
// Writes OUTDIR/edt.nii (float64 distance in mm to the nearest foreground voxel) and
// OUTDIR/erode_<r>.nii (uint8), and prints one JSON object per line:
//   {"op": "edt", "wall_s": [...], "cpu_s": [...]}   {"op": "erode", "radius_mm": r, ...}
// Times cover the library call only (not the file I/O); one entry per repetition.

#include <ctime>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "image/distance_transform.h"
#include "image/image_io.h"
#include "image/morphology.h"

using namespace proheart;

namespace {

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

template <class F>
void timed(const std::string& head, int repeat, F&& f) {
  std::vector<double> wall, cpu;
  for (int r = 0; r < repeat; ++r) {
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    f(r == repeat - 1);
    cpu.push_back(cpu_seconds() - c0);
    wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
  }
  std::printf("{%s, \"wall_s\": [", head.c_str());
  for (std::size_t i = 0; i < wall.size(); ++i) std::printf("%s%.6f", i ? ", " : "", wall[i]);
  std::printf("], \"cpu_s\": [");
  for (std::size_t i = 0; i < cpu.size(); ++i) std::printf("%s%.6f", i ? ", " : "", cpu[i]);
  std::printf("]}\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s MASK OUTDIR REPEAT R1 [R2 ...]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path out_dir = argv[2];
  const int repeat = std::atoi(argv[3]);
  const Mask3 mask = read_image<std::uint8_t>(argv[1]);
  Image3<double> edt;
  timed("\"op\": \"edt\"", repeat, [&](bool) { edt = distance_transform(mask); });
  write_image(edt, out_dir / "edt.nii");
  for (int a = 4; a < argc; ++a) {
    const double r = std::atof(argv[a]);
    Mask3 e;
    timed("\"op\": \"erode\", \"radius_mm\": " + std::string(argv[a]), repeat,
          [&](bool) { e = erode(mask, r); });
    write_image(e, out_dir / ("erode_" + std::string(argv[a]) + ".nii"));
  }
  return 0;
}
