// Surface readers (.obj, .ply, .stl, .vtp by PROHEART_FUZZ_EXT).
#include "fuzz_support.h"
#include "surface/surface_io.h"

PROHEART_FUZZ_FILE_READER(PROHEART_FUZZ_EXT, proheart::read_surface)
