# The proheart Python module (pybind11, for the interpreter found at the top level: Debian's
# /usr/bin/python3). Built into <build>/python/ so that tests run with PYTHONPATH=<build>/python.
# It links the library like a tool does (lib/io and everything above it, and the CGAL parts).
get_property(cgal_libs GLOBAL PROPERTY PROHEART_CGAL_LIBRARIES)
pybind11_add_module(proheart_python MODULE proheart_module.cpp)
set_target_properties(proheart_python PROPERTIES
  OUTPUT_NAME proheart
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(proheart_python PRIVATE proheart_io ${cgal_libs})
