# proheart_module(NAME [DEPS dep...] [CGAL_SOURCES file.cpp...])
# Builds lib/NAME/*.cpp into the static library proheart_NAME (an interface library while the
# module has headers only). Sources are globbed so a new file needs no edit here. Every module
# links the module before it in PROHEART_MODULES, so a module sees all modules above it.
#
# DEPS (third-party libraries) are linked PRIVATE, CGAL too: a module's headers never include them.
#
# CGAL_SOURCES (the few translation units that instantiate CGAL's heavy templates) go into a
# separate library proheart_NAME_cgal, linked by the tools and by this module's tests only, so
# that building the other modules and their tests never compiles CGAL.
option(PROHEART_LIB_UNITY "Compile the libraries four files per translation unit (not their CGAL parts)" ON)
function(proheart_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;CGAL_SOURCES" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  set(cgal_sources "")
  foreach(f IN LISTS ARG_CGAL_SOURCES)
    list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/${f})
    list(APPEND cgal_sources ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  endforeach()
  set(target proheart_${name})
  if(sources)
    add_library(${target} STATIC ${sources})
    if(PROHEART_LIB_UNITY)
      set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
    endif()
    set(scope PUBLIC)
  else()
    add_library(${target} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${target} ${scope} ${PROJECT_SOURCE_DIR}/lib)
  target_link_libraries(${target} ${scope} Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
  get_property(previous GLOBAL PROPERTY PROHEART_LAST_MODULE)
  if(previous)
    target_link_libraries(${target} ${scope} ${previous})
  endif()
  # Third-party libraries (HDF5, nifti, GDCM, OpenCV, zlib) stay PRIVATE: their headers are
  # visible only inside the module that wraps them, so an include of one anywhere else fails to
  # compile (static libraries still pass them on to the link).
  if(ARG_DEPS)
    if(sources)
      target_link_libraries(${target} PRIVATE ${ARG_DEPS})
    else()
      target_link_libraries(${target} INTERFACE ${ARG_DEPS})
    endif()
  endif()
  set_property(GLOBAL PROPERTY PROHEART_LAST_MODULE ${target})
  if(cgal_sources)
    add_library(${target}_cgal STATIC ${cgal_sources})
    target_link_libraries(${target}_cgal PUBLIC ${target} PRIVATE CGAL::CGAL)
    set_property(GLOBAL APPEND PROPERTY PROHEART_CGAL_LIBRARIES ${target}_cgal)
  endif()
endfunction()
