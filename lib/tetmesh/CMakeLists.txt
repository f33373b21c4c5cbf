# mesh_from_image.cpp includes no CGAL header, but it calls the decimation (surface_cgal) and the
# Mesh_3 meshers (this module's CGAL sources), so it lives in proheart_tetmesh_cgal with them.
proheart_module(tetmesh CGAL_SOURCES tetrahedralize.cpp tetrahedralize_labels.cpp mesh_from_image.cpp)
target_link_libraries(proheart_tetmesh_cgal PUBLIC proheart_surface_cgal)
