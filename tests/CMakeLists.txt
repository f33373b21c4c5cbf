# One GoogleTest executable per module: tests/<module>/*.cpp -> test_<module>, linked to that
# module (and so to the modules above it). Tests that run a tool find it in PROHEART_TOOLS_DIR;
# scripts/test.sh builds everything before ctest runs.
include(GoogleTest)
add_library(proheart_test_support INTERFACE)
target_include_directories(proheart_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(proheart_test_support INTERFACE
  PROHEART_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROHEART_BINARY_DIR="${PROJECT_BINARY_DIR}"
  PROHEART_TOOLS_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

# The tests' own code is set-up and checking around calls into the libraries (built optimised):
# it is compiled at -O1, four test files per translation unit (a unity build). On this 2-core
# machine that took the whole build from 14.9 to 12.2 minutes. Because four files share a
# translation unit, the helpers in their anonymous namespaces must not clash: the shared ones
# live in tests/support. PROHEART_TEST_UNITY=OFF compiles each file alone.
option(PROHEART_TEST_UNITY "Compile the tests four files per translation unit" ON)
function(proheart_test_build target)
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${target} PRIVATE -O1)
  endif()
  if(PROHEART_TEST_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
  endif()
endfunction()

foreach(m IN LISTS PROHEART_MODULES)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/*.cpp)
  if(test_sources)
    add_executable(test_${m} ${test_sources})
    target_link_libraries(test_${m} PRIVATE proheart_${m} proheart_test_support GTest::gtest_main)
    proheart_test_build(test_${m})
    if(TARGET proheart_${m}_cgal)
      target_link_libraries(test_${m} PRIVATE proheart_${m}_cgal)
    endif()
    if(m STREQUAL "tetmesh")
      target_link_libraries(test_${m} PRIVATE proheart_surface_cgal)
    endif()
    if(m STREQUAL "fem")
      # The elasticity tests mesh Lame's hollow sphere with CGAL, as users mesh (lib/tetmesh).
      target_link_libraries(test_${m} PRIVATE proheart_tetmesh_cgal proheart_surface_cgal)
      target_include_directories(test_${m} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tetmesh)
    endif()
    if(m STREQUAL "anatomy" OR m STREQUAL "ep")
      # The atlas and AHA tests measure against the phantom's analytic truth, the conduction
      # velocity tests on its box (lib/phantom).
      target_link_libraries(test_${m} PRIVATE proheart_phantom)
    endif()
    if(m STREQUAL "image")
      # The DICOM tests write their own files with GDCM (third-party libraries are private to
      # the modules that wrap them, so a test that uses one says so).
      target_link_libraries(test_${m} PRIVATE proheart_gdcm)
    endif()
    if(m STREQUAL "segmentation")
      # Segmentation is measured on the phantom's exact truth and read back through the model
      # and series files (lib/phantom, lib/io come after it in the module order).
      target_link_libraries(test_${m} PRIVATE proheart_io)
    endif()
    gtest_discover_tests(test_${m} WORKING_DIRECTORY ${PROJECT_BINARY_DIR} DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS ${m})
  endif()
endforeach()

# Numerical hard cases run through the tools (label hard; issue 13): tests/hard_cases/.
add_executable(test_hard_cases ${CMAKE_CURRENT_SOURCE_DIR}/hard_cases/test_hard_cases.cpp)
target_link_libraries(test_hard_cases PRIVATE proheart_core proheart_test_support GTest::gtest_main)
proheart_test_build(test_hard_cases)
gtest_discover_tests(test_hard_cases WORKING_DIRECTORY ${PROJECT_BINARY_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS hard)

# The "Sample runs" of every tool's header run as smoke tests (label smoke), so the documented
# commands cannot rot: tests/sample_runs.py parses and runs them in build/sample_runs/<tool>/.
file(GLOB tool_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/*.cpp)
foreach(src IN LISTS tool_sources)
  get_filename_component(tool ${src} NAME_WE)
  add_test(NAME sample_runs.${tool}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sample_runs.py ${src}
                   --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --work ${PROJECT_BINARY_DIR}/sample_runs/${tool})
  set_tests_properties(sample_runs.${tool} PROPERTIES LABELS smoke)
endforeach()
