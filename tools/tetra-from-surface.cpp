// tetra-from-surface: tetrahedral mesh of the volume bounded by a closed surface (CGAL Mesh_3,
// polyhedral domain). The surface may hold several closed components: an outer one and inner
// cavities (holes); only the wall between them is meshed. Criteria are in mm; a size left out
// is automatic (the mean edge length of the surface; facet distance a tenth of it).
//
// Sample runs:
//   tetra-from-surface heart.ply heart.vtu
//   tetra-from-surface heart.vtp heart.vtu --cell-size 3 --facet-size 3 --facet-distance 0.3
//       --quality heart_quality.json
//
// Writes OUT.vtu (VTK tetra cells, positively oriented) and, with --quality, a JSON file with
// the quality measures (tet_quality) and the effective options. Exit 2 on bad input (surface
// not closed or not manifold, impossible criteria).

#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "surface/surface_io.h"
#include "tetmesh/quality.h"
#include "tetmesh/tetrahedralize.h"
#include "tetmesh/vtu_io.h"
#include "tool_main.h"

int main(int argc, char** argv) {
  using namespace proheart;
  CLI::App app{"Tetrahedral mesh (CGAL Mesh_3) of the volume bounded by a closed surface"};
  std::string in, out, quality_json;
  TetCriteria c;
  app.add_option("SURFACE", in, "Closed triangle surface (.obj, .ply, .stl, .vtp)")->required();
  app.add_option("OUT", out, "Output tetrahedral mesh (.vtu)")->required();
  app.add_option("--facet-angle", c.facet_angle_deg, "Min angle of boundary triangles (degrees, (0, 30])")
      ->capture_default_str();
  auto* o_fs = app.add_option("--facet-size", c.facet_size_mm, "Max boundary triangle Delaunay-ball radius (mm, > 0)");
  auto* o_fd = app.add_option("--facet-distance", c.facet_distance_mm, "Max surface approximation error (mm, > 0)");
  app.add_option("--radius-edge", c.cell_radius_edge_ratio, "Max tet circumradius / shortest edge (>= 2)")
      ->capture_default_str();
  auto* o_cs = app.add_option("--cell-size", c.cell_size_mm, "Max tet circumradius (mm, > 0)");
  bool no_perturb = false, no_exude = false;
  app.add_flag("--no-perturb", no_perturb, "Skip sliver perturbation");
  app.add_flag("--no-exude", no_exude, "Skip sliver exudation");
  app.add_option("--seed", c.seed, "Random seed (equal seeds give equal meshes)")->capture_default_str();
  app.add_option("--quality", quality_json, "Write the quality measures to this JSON file");

  return tool_main(app, argc, argv, [&] {
    // Explicit sizes must be positive; left out, they are automatic (0 in TetCriteria).
    for (auto [opt, v] : {std::pair{o_fs, c.facet_size_mm}, {o_fd, c.facet_distance_mm}, {o_cs, c.cell_size_mm}})
      PROHEART_REQUIRE(opt->count() == 0 || v > 0, "", opt->get_name(), "must be > 0 mm, got " << v);
    c.perturb = !no_perturb;
    c.exude = !no_exude;
    PROHEART_REQUIRE(file_extension(out) == ".vtu", out, "OUT", "expected a .vtu file name");
    require_not_an_input(out, {in});
    if (!quality_json.empty()) require_not_an_input(quality_json, {in, out});
    const nlohmann::json options = {{"surface", in},
                                    {"facet_angle_deg", c.facet_angle_deg},
                                    {"facet_size_mm", c.facet_size_mm},
                                    {"facet_distance_mm", c.facet_distance_mm},
                                    {"cell_radius_edge_ratio", c.cell_radius_edge_ratio},
                                    {"cell_size_mm", c.cell_size_mm},
                                    {"perturb", c.perturb},
                                    {"exude", c.exude},
                                    {"seed", c.seed}};
    PROHEART_DEBUG("options: " << options.dump());

    Stopwatch clock;
    const TriMesh surface = read_surface(in);
    TetMesh mesh;
    try {
      mesh = tetrahedralize_surface(surface, c);
    } catch (const InputError& e) {
      if (!e.file().empty() || e.field() != "surface") throw;
      std::string what = e.what();  // "surface: ..." -> name the file too
      throw InputError(in, e.field(), what.substr(e.field().size() + 2));
    }
    const double ms = clock.elapsed_ms();
    const TetQuality q = tet_quality(mesh);
    PROHEART_ASSERT(q.inverted == 0 && q.flat == 0, "meshing produced inverted or flat tets");
    write_vtu(out, mesh);
    if (!quality_json.empty()) {
      AtomicFile f(quality_json);
      std::ofstream(f.temp_path()) << nlohmann::json{{"quality", to_json(q)}, {"options", options},
                                                      {"time_ms", ms}}.dump(2)
                                   << '\n';
      f.commit();
    }
    std::cout << "tetra-from-surface: " << surface.face_count() << " faces -> " << q.tets << " tets, "
              << mesh.point_count() << " points, volume " << q.volume_mm3 << " mm3, dihedral "
              << q.min_dihedral_deg << ".." << q.max_dihedral_deg << " deg, radius-edge max "
              << q.max_radius_edge_ratio << ", " << ms / 1000 << " s -> " << out << '\n';
    return 0;
  });
}
