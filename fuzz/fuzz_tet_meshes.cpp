// Tet-mesh readers: VTK .vtu and medit .mesh by PROHEART_FUZZ_EXT.
#include "fuzz_support.h"
#include "tetmesh/medit_io.h"
#include "tetmesh/vtu_io.h"

namespace {
proheart::TetMesh read_tets(const std::filesystem::path& p) {
  if (p.extension() == ".mesh") return proheart::read_medit(p);
  return proheart::read_vtu(p);
}
}  // namespace

PROHEART_FUZZ_FILE_READER(PROHEART_FUZZ_EXT, read_tets)
