proheart_module(surface DEPS CGAL::CGAL)
