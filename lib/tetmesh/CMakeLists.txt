proheart_module(tetmesh DEPS CGAL::CGAL)
