// Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/) with proheart's own
// writers: small valid files of every format, so that the fuzzers start inside each parser.
//   make_corpus DIR      (scripts/fuzz.sh --corpus runs it; the output is committed)
#include <filesystem>
#include <fstream>
#include <iostream>

#include "image/image_io.h"
#include "io/heart_model_io.h"
#include "io/time_series.h"
#include "surface/surface_io.h"
#include "tetmesh/medit_io.h"
#include "tetmesh/structured.h"
#include "tetmesh/vtu_io.h"

using namespace proheart;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_corpus DIR\n";
    return 2;
  }
  const fs::path d = argv[1];
  for (const char* t : {"metaimage", "image_h5", "obj", "ply", "stl", "vtp", "vtu", "medit", "heart_model", "time_series"})
    fs::create_directories(d / t);

  ImageGeometry g = ImageGeometry::axis_aligned(Vec3i(3, 3, 2), Vec3(1.5, 1.5, 8), Vec3(-3, 2, 1));
  Image3<float> img(g, 0.f);
  for (std::size_t i = 0; i < img.size(); ++i) img.data()[i] = static_cast<float>(i % 5);
  write_image(img, d / "metaimage" / "float.mha");
  write_image(img, d / "image_h5" / "float.h5");
  Sequence4 seq;
  seq.times_ms = {0, 100};
  seq.frames = {img, img};
  write_sequence(seq, d / "image_h5" / "sequence.h5");

  const TetMesh box = structured_box(Vec3::Zero(), Vec3(2, 1, 1), 1);  // 12 tets
  TriMesh tri;
  tri.V = Points(4, 3);
  tri.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  tri.F = Triangles(4, 3);
  tri.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  write_surface(tri, d / "obj" / "tet.obj");
  write_surface(tri, d / "ply" / "tet.ply");
  write_surface(tri, d / "stl" / "tet.stl");
  write_surface(tri, d / "vtp" / "tet.vtp");
  write_vtu(d / "vtu" / "box.vtu", box);
  write_medit(d / "medit" / "box.mesh", box);

  HeartModel hm;
  hm.mesh = box;
  hm.aha.assign(static_cast<std::size_t>(box.tet_count()), 1);
  hm.labels.assign(static_cast<std::size_t>(box.tet_count()), 2);
  hm.fibres = Points::Zero(box.tet_count(), 3);
  hm.fibres.col(0).setOnes();
  hm.surfaces["lv_endo"] = tri.F;
  hm.metadata["tool"] = "make_corpus";
  write_heart_model(hm, d / "heart_model" / "box.h5");

  TimeSeries ts;
  ts.mesh = box;
  ts.times_ms = {0, 10};
  ts.displacement = {Points::Zero(box.point_count(), 3), Points::Constant(box.point_count(), 3, 0.1)};
  ts.point_fields["u"] = {Eigen::VectorXd::Zero(box.point_count()), Eigen::VectorXd::Ones(box.point_count())};
  ts.static_point_fields["activation_time_ms"] = Eigen::VectorXd::LinSpaced(box.point_count(), 0, 5);
  ts.metadata["tool"] = "make_corpus";
  write_time_series(ts, d / "time_series" / "series.h5");
  std::cout << "make_corpus: wrote " << d << "\n";
  return 0;
}
