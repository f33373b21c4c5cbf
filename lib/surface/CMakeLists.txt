proheart_module(surface DEPS ZLIB::ZLIB CGAL_SOURCES decimate.cpp hausdorff.cpp)
