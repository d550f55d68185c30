// Internal to hood_cloth_mesh: the PLY reader of load_mesh(). PLY files are read here, not by
// assimp: assimp 5.2's PLY reader looped forever on malformed headers, reserved memory for
// whatever counts a header claimed, and followed face indices it had not checked (an index past
// 2^32 made it ask for 32 GiB); this reader checks every count and index against the bytes
// before it allocates or follows them.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "file_triangles.h"

namespace hood_cloth {
namespace detail {

/// Where the PLY magic number ("ply", any case) of `data` is, after the bytes a line reader
/// skips before a first line ('\n', '\r', '\f', '\0') and blanks; std::string::npos when `data`
/// does not start like a PLY file.
size_t ply_magic_offset(const char* data, size_t size);

/// Whether `extension` (no dot) names PLY, in any case.
bool is_ply_extension(const std::string& extension);

/// Reads the `size` bytes of a whole PLY file (ASCII, binary little or big endian) at `data`:
/// the x, y, z properties of the "vertex" element and the "vertex_indices" (or "vertex_index")
/// list of the "face" element; other elements and properties are checked and skipped. Polygons
/// are split by triangulate(); faces of fewer than three corners are skipped.
/// Throws MeshError naming `name` and the line (ASCII) or byte offset (binary) for: no PLY magic
/// number, a malformed header (the PLY specification's line structure, element counts more than
/// the bytes after it can hold), no vertex element or no x, y, z, a body that ends early, a
/// value that is not a number, a list length that is not a non-negative integer, a face index
/// that is not an integer in [0, vertex count).
FileTriangles read_ply(const char* data, size_t size, const std::string& name);

}  // namespace detail
}  // namespace hood_cloth
