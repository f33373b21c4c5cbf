proheart_module(surface DEPS CGAL::CGAL ZLIB::ZLIB)
