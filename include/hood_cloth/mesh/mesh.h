// Loading, validating, repairing and writing triangle meshes.
//
// Frames and units: hood_cloth works in metres with z up (REP-103). load_mesh() returns the
// coordinates the file describes, in metres where the format says which unit it uses, and never
// rotates the up axis: a Y-up file (every glTF file, most COLLADA/OBJ exports of modelling
// tools) comes out Y-up, and the caller places it with a transform of its own. Per format:
//  - COLLADA: <unit meter="..."> is applied (assimp converts to metres); <up_axis> is ignored.
//  - glTF 2.0: metres by specification; Y-up by specification, not rotated.
//  - OBJ, PLY, STL: carry no unit; options.scale is the conversion to metres.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for a mesh file or mesh array that cannot be used; what() names the mesh and the reason.
class MeshError : public Error {
 public:
  using Error::Error;
};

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

struct MeshLoadOptions {
  /// Multiplies every coordinate after loading (file units -> metres). Must be finite and > 0.
  double scale = 1.0;
  /// Vertices closer than this (metres, after scaling) are welded into one. Must be finite and
  /// >= 0 (0 welds only identical positions). Welding is needed because files split a vertex
  /// wherever its normal or texture coordinate changes (an STL file splits every vertex).
  double weld_tolerance = 1e-9;
  /// Run validate_mesh() and apply the repairs described there.
  bool validate = true;
  /// Options of that validation. With remove_degenerate, triangles that welding collapsed (two
  /// corners closer than weld_tolerance) are dropped as well; otherwise they make it fail.
  MeshValidationOptions validation;
};

/// Loads a triangle mesh. PLY (ascii and binary, told by its "ply" magic number or its
/// extension) and Wavefront OBJ (told by its extension or, with none that assimp knows, by its
/// first statement) are read by the project's own checked readers (assimp 5.2's hung, asked for 32
/// GiB or crashed on malformed files); STL (ascii and binary), COLLADA, glTF/GLB and the other
/// formats assimp reads go through assimp. Polygons are triangulated, point and line primitives
/// dropped, all sub-meshes of the file merged (with the node transforms of the scene applied, so an
/// instanced mesh appears once per node), vertices welded by position (options.weld_tolerance),
/// then, with options.validate, validated and repaired as validate_mesh() does with `path` as
/// the name. Units and frame: see the top of this file; coordinates are file units times
/// options.scale. assimp stores coordinates as 32-bit floats, so coordinates loaded through it
/// have float precision (about 1e-7 relative); OBJ and PLY coordinates keep the file's
/// precision, and their vertices keep the file's order (those on no triangle dropped).
/// Throws MeshError naming `path` when the file is missing, cannot be parsed (a PLY file is
/// checked whole before anything is allocated: its header's line structure, element counts the
/// rest of the file can hold, list lengths, face indices against the vertex count, each value a
/// number; an OBJ file statement by statement, as src/mesh/read_obj.h lists), references
/// vertices it does not have, holds no triangles, fails validation, or when the options are
/// invalid.
TriMesh load_mesh(const std::string& path, const MeshLoadOptions& options = {});

/// As load_mesh(), from the `size` bytes of a mesh file held in memory at `data` (a file received
/// over the network, a fuzzer's input). `format` is the extension that picks the reader ("obj",
/// "ply", "stl", "dae", "glb", ...; letters and digits, no dot); "" guesses from the content
/// (OBJ by its first statement, binary glTF by its magic number, else assimp). Bytes that start
/// like PLY are read as PLY whatever the hint. References to other files (an OBJ's material
/// library, a glTF's external buffers) do not resolve. `name` stands for the file in error
/// messages. Throws MeshError naming `name` for no bytes, an invalid `format`, and as load_mesh()
/// does.
TriMesh load_mesh_from_memory(const void* data, size_t size, const std::string& format,
                              const std::string& name, const MeshLoadOptions& options = {});

/// Writes a mesh as OBJ (".obj"), binary STL (".stl") or ASCII PLY (".ply"), picked by the
/// extension (case-insensitive). OBJ and PLY keep full double precision; STL stores 32-bit
/// floats and one facet normal per triangle (from the right-hand rule). Vertex order and
/// triangle winding are kept (an STL reader splits and re-welds vertices).
/// Throws MeshError naming `path` for an unsupported extension, a mesh with non-finite
/// coordinates or out-of-range indices, or when the file cannot be written.
void save_mesh(const TriMesh& mesh, const std::string& path);

/// Merges vertices closer than `tolerance` (metres, finite, >= 0) and re-indexes the triangles.
/// Greedy in vertex order: each vertex joins the first earlier kept vertex within `tolerance`,
/// so kept vertices keep their relative order and their positions. Triangles are kept as they
/// are, including those whose corners were merged into one vertex (see validate_mesh).
/// Vertices with non-finite coordinates are never merged (validate_mesh reports them).
/// Returns the number of vertices removed. Throws MeshError for an invalid tolerance.
int weld_vertices(TriMesh& mesh, double tolerance);

/// What validate_mesh() repaired.
struct MeshRepairReport {
  int removed_unreferenced_vertices = 0;
  int removed_degenerate_triangles = 0;
  int flipped_triangles = 0;
  /// Connected components of the repaired mesh, as MeshTopology::num_components counts them.
  int connected_components = 0;
};

/// Checks a mesh and repairs it in place where options allow. Fails (MeshError, message starting
/// with `name`) on: no vertices or no triangles, NaN or infinite coordinates, indices out of
/// range, triangles repeating a vertex, non-manifold edges (more than two triangles), duplicate
/// triangles (the same three vertices in any order), and, where not repaired, zero-area
/// triangles, unreferenced vertices and inconsistent orientation. Several connected components
/// are valid. Indices in messages refer to the mesh as passed in.
/// Repairs: zero-area triangles are removed; unreferenced vertices are removed and the
/// triangles re-indexed (the other vertices keep their order); each edge-connected set of
/// triangles is made consistently oriented by flipping the triangles that disagree with the
/// majority of that set (ties keep the orientation of its lowest-numbered triangle).
/// Non-orientable sets of triangles (a Moebius strip) fail. On failure `mesh` is unchanged.
MeshRepairReport validate_mesh(TriMesh& mesh, const std::string& name,
                               const MeshValidationOptions& options = {});

}  // namespace hood_cloth
