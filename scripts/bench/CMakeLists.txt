# Benchmark drivers: small executables that time one library kernel on an input file, run as
# subprocesses by the scripts in this folder (scripts/bench/*.py), which run the peers too.
add_executable(bench_marching_cubes_driver bench_marching_cubes_driver.cpp)
target_link_libraries(bench_marching_cubes_driver PRIVATE proheart_surface)
# Electrophysiology benchmark (scripts/bench/bench_ep.sh).
add_executable(bench_ep bench_ep.cpp)
target_link_libraries(bench_ep PRIVATE proheart_ep proheart_io)
# Conduction velocity on slabs meshed by mesh-from-image (scripts/bench/bench_cv.sh).
add_executable(bench_cv bench_cv.cpp)
target_link_libraries(bench_cv PRIVATE proheart_ep proheart_io)
# Distance transform and ball morphology benchmark (scripts/bench/bench_morphology.py).
add_executable(bench_morphology_driver bench_morphology_driver.cpp)
target_link_libraries(bench_morphology_driver PRIVATE proheart_image)
# Cardiac-cycle benchmark (scripts/bench/bench_cycle.sh).
add_executable(bench_cycle bench_cycle.cpp)
target_link_libraries(bench_cycle PRIVATE proheart_mechanics proheart_io)
# Lamé sphere elasticity benchmark against FEniCS (scripts/bench/bench_lame.py); meshes with CGAL
# from the icospheres of tests/tetmesh/analytic_surfaces.h.
add_executable(bench_lame_driver bench_lame_driver.cpp)
target_link_libraries(bench_lame_driver PRIVATE proheart_fem proheart_tetmesh_cgal proheart_surface_cgal)
target_include_directories(bench_lame_driver PRIVATE ${PROJECT_SOURCE_DIR}/tests/tetmesh)
add_executable(bench_ep_spatial bench_ep_spatial.cpp)
target_link_libraries(bench_ep_spatial PRIVATE proheart_ep)
