// Internal to hood_cloth_mesh: the Wavefront OBJ reader of load_mesh(). OBJ files are read here,
// not by assimp: assimp 5.2's OBJ importer crashed on a malformed file (a write through a bad
// pointer, found by fuzz_mesh) and allocates and fills a 16 MiB stream buffer for every file.
#pragma once

#include <cstddef>
#include <string>

#include "file_triangles.h"

namespace hood_cloth {
namespace detail {

/// Whether `extension` (no dot) names OBJ, in any case.
bool is_obj_extension(const std::string& extension);

/// Whether the `size` bytes at `data` look like an OBJ file to a loader given no format: the
/// first statement (after blank lines and '#' comments) is one of OBJ's vertex, face, grouping or
/// material statements (v, vt, vn, vp, f, l, p, o, g, s, mtllib, usemtl) followed by a blank.
bool looks_like_obj(const char* data, size_t size);

/// Reads the `size` bytes of a whole OBJ file at `data`: the positions of the `v` statements
/// (x y z; x y z w as x/w y/w z/w; x y z r g b [a] with the colour ignored) and the polygons of
/// the `f` statements, whose corners are `v`, `v/vt`, `v//vn` or `v/vt/vn` with 1-based indices,
/// negative ones counting back from the last vertex read so far; a positive index may name a
/// vertex defined later in the file. Texture coordinates, normals, groups, materials, points,
/// lines, free-form geometry and unknown statements are skipped; a line ending in a backslash
/// continues on the next one; '#' starts a comment. Polygons are split by triangulate(); faces
/// of fewer than three corners are skipped. Coordinates keep double precision.
/// Throws MeshError naming `name` and the line for: a NUL byte (not a text file), a `v` with a
/// count of numbers other than 3, 4, 6 or 7, a value that is not a number (beyond double's
/// range a number is an infinity, which validation reports), w = 0, a corner that is not an integer
/// (or the vt and vn fields of one), index 0, an index out of range, more than 2^31 - 1 vertices.
FileTriangles read_obj(const char* data, size_t size, const std::string& name);

}  // namespace detail
}  // namespace hood_cloth
