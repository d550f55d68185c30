// Loading, validating, repairing and writing triangle meshes.
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for a mesh file or mesh array that cannot be used; what() names the mesh and the reason.
class MeshError : public Error {
 public:
  using Error::Error;
};

struct MeshLoadOptions {
  /// Multiplies every coordinate after loading (file units -> metres). Must be finite and > 0.
  double scale = 1.0;
  /// Vertices closer than this (metres, after scaling) are welded into one.
  double weld_tolerance = 1e-9;
  /// Run validate_mesh() and apply the repairs described there.
  bool validate = true;
};

/// Loads a triangle mesh through assimp (OBJ, PLY, STL, COLLADA, glTF, ...). Faces are
/// triangulated, duplicate vertices welded, all sub-meshes of the file merged (with the node
/// transforms of the scene applied). Units: file units times options.scale.
/// Throws MeshError naming `path` when the file is missing, unreadable, empty or invalid.
TriMesh load_mesh(const std::string& path, const MeshLoadOptions& options = {});

/// Writes a mesh as OBJ (".obj"), binary STL (".stl") or PLY (".ply"), picked by extension.
/// Throws MeshError when the file cannot be written.
void save_mesh(const TriMesh& mesh, const std::string& path);

struct MeshValidationOptions {
  /// Triangles with area below this (m^2) are "zero-area".
  double min_triangle_area = 1e-12;
  /// Remove vertices referenced by no triangle (and re-index) instead of failing.
  bool remove_unreferenced = true;
  /// Remove zero-area triangles instead of failing.
  bool remove_degenerate = true;
  /// Flip triangles so that every component is consistently oriented, instead of failing.
  /// Non-orientable components (a Moebius strip) still fail.
  bool fix_orientation = true;
};

/// What validate_mesh() repaired.
struct MeshRepairReport {
  int removed_unreferenced_vertices = 0;
  int removed_degenerate_triangles = 0;
  int flipped_triangles = 0;
  int connected_components = 0;
};

/// Checks a mesh and repairs it in place where options allow. Fails (MeshError, message starting
/// with `name`) on: no vertices or no triangles, NaN or infinite coordinates, indices out of
/// range, triangles repeating a vertex, non-manifold edges (more than two triangles), duplicate
/// triangles, and, where not repaired, zero-area triangles, unreferenced vertices and
/// inconsistent orientation. Several connected components are valid.
MeshRepairReport validate_mesh(TriMesh& mesh, const std::string& name,
                               const MeshValidationOptions& options = {});

}  // namespace hood_cloth
