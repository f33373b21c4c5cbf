#pragma once
// Triangle-surface files, chosen by extension: Wavefront .obj, Stanford .ply (ascii, binary
// little- and big-endian), .stl (ascii and binary), VTK XML .vtp (through lib/surface/vtk_xml.h:
// point and cell data arrays are not kept by these two functions; use read_vtp/write_vtp for them).
//
// Coordinates are stored as written (mm, the world frame of the mesh). STL stores each triangle
// with its own three float32 vertices: on read, exactly equal positions are merged into one
// shared vertex (in order of first appearance), so a closed surface reads back closed. PLY and OBJ
// faces with more than three vertices are split into fans on read.

#include <filesystem>

#include "surface/tri_mesh.h"

namespace proheart {

/// How write_surface encodes the file.
struct SurfaceWriteOptions {
  bool binary = true;  ///< PLY, STL: binary (little-endian) or ascii; VTP: appended raw or ascii;
                      ///< OBJ is always ascii
  /// One line of text (the JSON of how the surface was made) kept in the file: a `#` line in
  /// OBJ, a `comment` line in PLY, an XML comment in VTP; STL has no room for it (an 80-byte
  /// header) and drops it. Line breaks are written as spaces.
  std::string comment;
};

/// Reads a surface; the format from the extension (.obj, .ply, .stl, .vtp; case-insensitive).
/// Throws InputError naming the file and the field (header line, element, "face 12", "facet 7")
/// for a missing or unreadable file, an unknown extension, a malformed or truncated file, a
/// non-finite coordinate or a face index out of range.
TriMesh read_surface(const std::filesystem::path& path);

/// Writes a surface; the format from the extension. The file appears complete or not at all
/// (written to a temporary name, then renamed). STL stores float32 coordinates and unit face
/// normals; OBJ and PLY keep doubles exactly (OBJ: shortest round-trip decimal; PLY: float64).
void write_surface(const TriMesh& mesh, const std::filesystem::path& path, const SurfaceWriteOptions& options = {});

}  // namespace proheart
