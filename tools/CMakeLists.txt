# One executable per tools/<name>.cpp: parse arguments, call the library, write outputs.
get_property(cgal_libs GLOBAL PROPERTY PROHEART_CGAL_LIBRARIES)
file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS tool_sources)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE proheart_io ${cgal_libs} CLI11::CLI11)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # A tool parses its arguments, calls the libraries (built optimised) and writes: its own
  # translation unit, most of it CLI11's header-only parser, is compiled at -O1 (heart-report:
  # 20 -> 15 s to compile).
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${name} PRIVATE -O1)
  endif()
endforeach()
# simulate-heart runs the distributed EP solve under mpirun when the PETSc backend is built.
if(TARGET proheart_parallel)
  target_link_libraries(simulate-heart PRIVATE proheart_parallel)
endif()
