// tetra-from-surface: tetrahedral mesh of the volume bounded by a closed surface (CGAL Mesh_3,
// polyhedral domain). The surface may hold several closed components: an outer one and inner
// cavities (holes); only the wall between them is meshed. Criteria are in mm, with the defaults
// of mesh-from-image (a heart: 3 mm sizes, 0.5 mm facet distance); a size of 0 is automatic (the
// mean edge length of the surface; facet distance a tenth of it).
//
// Sample runs:
//   image-threshold sample_data/static/labels.nii.gz -o myo.nii.gz --range 1 1
//   surface-from-mask myo.nii.gz -o heart.ply --decimate-faces 6000
//   tetra-from-surface heart.ply -o heart.vtu
//   tetra-from-surface heart.ply -o heart_coarse.vtu --cell-size 5 --facet-size 5 --facet-distance 1
//       --quality heart_quality.json
//
// Writes OUT.vtu (VTK tetra cells, positively oriented) and, with --quality, a JSON file with
// the quality measures (tet_quality) and the effective options. Exit 2 on bad input (surface
// not closed or not manifold, impossible criteria).

#include <fstream>
#include <iostream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "io/report.h"
#include "surface/surface_io.h"
#include "tetmesh/quality.h"
#include "tetmesh/tetrahedralize.h"
#include "tetmesh/vtu_io.h"
#include "cli.h"

int main(int argc, char** argv) {
  using namespace proheart;
  cli::Tool tool{"tetra-from-surface", "Tetrahedral mesh (CGAL Mesh_3) of the volume bounded by a closed surface"};
  std::string in, out, quality_json;
  TetCriteria c;
  tool.input("surface", in, "Closed triangle surface (.obj, .ply, .stl, .vtp)");
  tool.output(out, "Output tetrahedral mesh (.vtu)");
  tool.mesh_criteria(c);
  tool.option("--quality", quality_json, "Write the quality measures to this JSON file");

  return tool.run(argc, argv, [&] {
    PROHEART_REQUIRE(file_extension(out) == ".vtu", out, "--out", "expected a .vtu file name");
    require_not_an_input(out, {in});
    if (!quality_json.empty()) require_not_an_input(quality_json, {in, out});
    const nlohmann::json record = tool.record();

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
    VtkWriteOptions wo;
    wo.comment = record.dump();
    write_vtu(out, mesh, {}, {}, wo);
    if (!quality_json.empty())
      write_json_file({{"quality", to_json(q)}, {"made_by", record}, {"time_ms", ms}}, quality_json);
    std::cout << "tetra-from-surface: " << surface.face_count() << " faces -> " << q.tets << " tets, "
              << mesh.point_count() << " points, volume " << q.volume_mm3 << " mm3, dihedral "
              << q.min_dihedral_deg << ".." << q.max_dihedral_deg << " deg, radius-edge max "
              << q.max_radius_edge_ratio << ", " << ms / 1000 << " s -> " << out << '\n';
    return 0;
  });
}
