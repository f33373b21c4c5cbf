# surface_from_mask.cpp includes no CGAL header but calls the decimation, so it lives with it.
proheart_module(surface DEPS ZLIB::ZLIB CGAL_SOURCES decimate.cpp hausdorff.cpp surface_from_mask.cpp)
