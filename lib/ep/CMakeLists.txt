proheart_module(ep)
# The conduction-velocity calibration meshes its slab with CGAL Mesh_3 (ep/cv_calibration.h: the
# mesher the models are made with). Linked privately: users of lib/ep link it (a static library's
# private dependency is link-only) but do not compile with CGAL's flags.
target_link_libraries(proheart_ep PRIVATE proheart_tetmesh_cgal)
