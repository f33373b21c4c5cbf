proheart_module(core DEPS proheart_hdf5 proheart_xxhash)
target_compile_definitions(proheart_core PUBLIC PROHEART_VERSION="${PROJECT_VERSION}")
