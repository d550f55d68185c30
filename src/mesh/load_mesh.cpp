// load_mesh() and weld_vertices().
#include <assimp/BaseImporter.h>
#include <assimp/config.h>
#include <assimp/importerdesc.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include "hood_cloth/mesh/mesh.h"
#include "read_obj.h"
#include "read_ply.h"

namespace hood_cloth {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw MeshError(fmt::format("{}: {}", path, reason));
}

using Cell = std::array<std::int64_t, 3>;

struct CellHash {
  size_t operator()(const Cell& c) const {
    // Large odd multipliers spread neighbouring cells over the buckets.
    const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v); };
    return static_cast<size_t>(u(c[0]) * 0x9E3779B97F4A7C15ULL ^ u(c[1]) * 0xC2B2AE3D27D4EB4FULL ^
                               u(c[2]) * 0x165667B19E3779F9ULL);
  }
};

/// Appends the triangles of every mesh under `node`, transformed to the scene root frame.
/// Indices are checked: assimp's readers do not all check them (its PLY reader let a face naming
/// vertex 20 of 4 through), and aiProcess_ValidateDataStructure may not catch every case.
void collect(const aiScene& scene, const aiNode& node, const Eigen::Matrix4d& parent,
             const std::string& name, std::vector<Vec3>& vertices,
             std::vector<std::array<int, 3>>& triangles) {
  Eigen::Matrix4d local;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) local(r, c) = node.mTransformation[r][c];
  }
  const Eigen::Matrix4d to_root = parent * local;  // assimp matrices act on column vectors
  // A mirroring transform turns counter-clockwise into clockwise; glTF states it, and it holds
  // for every format: swap two corners to keep the winding seen from the same side.
  const bool mirrored = to_root.topLeftCorner<3, 3>().determinant() < 0.0;
  std::vector<int> index;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    if (node.mMeshes[m] >= scene.mNumMeshes || scene.mMeshes[node.mMeshes[m]] == nullptr) {
      fail(name, fmt::format("node '{}' references mesh {} of {}", node.mName.C_Str(),
                             node.mMeshes[m], scene.mNumMeshes));
    }
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    // Only vertices used by a triangle are kept: points and lines are dropped with their vertices.
    index.assign(mesh.mNumVertices, -1);
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // a point or a line (polygons were triangulated)
      std::array<int, 3> tri;
      for (int k = 0; k < 3; ++k) {
        const unsigned v = face.mIndices[k];
        if (v >= mesh.mNumVertices) {
          fail(name, fmt::format("face {} of mesh {} references vertex {}, out of range [0, {})", f,
                                 node.mMeshes[m], v, mesh.mNumVertices));
        }
        if (index[v] < 0) {
          index[v] = static_cast<int>(vertices.size());
          const aiVector3D& p = mesh.mVertices[v];
          const Eigen::Vector4d q = to_root * Eigen::Vector4d(p.x, p.y, p.z, 1.0);
          vertices.push_back(q.head<3>() / q[3]);
        }
        tri[k] = index[v];
      }
      if (mirrored) std::swap(tri[1], tri[2]);
      triangles.push_back(tri);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    collect(scene, *node.mChildren[c], to_root, name, vertices, triangles);
  }
}

}  // namespace

int weld_vertices(TriMesh& mesh, double tolerance) {
  if (!std::isfinite(tolerance) || tolerance < 0.0) {
    throw MeshError(
        fmt::format("weld_vertices: tolerance must be finite and >= 0 m, got {}", tolerance));
  }
  const int n = mesh.num_vertices();
  if (n == 0) return 0;
  double extent = 0.0;
  for (int v = 0; v < n; ++v) {
    if (mesh.vertices.row(v).allFinite()) {
      extent = std::max(extent, mesh.vertices.row(v).cwiseAbs().maxCoeff());
    }
  }
  // A cell at least as large as the tolerance puts every match in the 27 cells around a point;
  // the floor on the size keeps cell coordinates far inside int64 for tiny tolerances.
  const double cell_size =
      std::max({tolerance, extent * 1e-12, std::numeric_limits<double>::min()});
  const double tol2 = tolerance * tolerance;

  std::unordered_map<Cell, int, CellHash> first_in_cell;  // -> head of a list through `next`
  first_in_cell.reserve(n);
  std::vector<int> next;  // next kept vertex of the same cell, over kept vertices
  std::vector<int> kept;  // original index of each kept vertex
  std::vector<int> new_index(n);
  for (int v = 0; v < n; ++v) {
    const Vec3 p = mesh.vertices.row(v).transpose();
    const int id = static_cast<int>(kept.size());
    if (!p.allFinite()) {
      new_index[v] = id;
      kept.push_back(v);
      next.push_back(-1);
      continue;
    }
    Cell cell;
    for (int k = 0; k < 3; ++k) cell[k] = static_cast<std::int64_t>(std::floor(p[k] / cell_size));
    int match = -1;
    for (int dx = -1; dx <= 1 && match < 0; ++dx) {
      for (int dy = -1; dy <= 1 && match < 0; ++dy) {
        for (int dz = -1; dz <= 1 && match < 0; ++dz) {
          const auto it = first_in_cell.find({cell[0] + dx, cell[1] + dy, cell[2] + dz});
          if (it == first_in_cell.end()) continue;
          for (int k = it->second; k >= 0; k = next[k]) {
            if ((mesh.vertices.row(kept[k]).transpose() - p).squaredNorm() <= tol2) {
              match = k;
              break;
            }
          }
        }
      }
    }
    if (match >= 0) {
      new_index[v] = match;
      continue;
    }
    new_index[v] = id;
    kept.push_back(v);
    const auto [it, inserted] = first_in_cell.try_emplace(cell, id);
    next.push_back(inserted ? -1 : it->second);
    it->second = id;
  }
  const int num_kept = static_cast<int>(kept.size());
  if (num_kept == n) return 0;
  Points welded(num_kept, 3);
  for (int k = 0; k < num_kept; ++k) welded.row(k) = mesh.vertices.row(kept[k]);
  mesh.vertices = std::move(welded);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.faces(f, k);
      if (v >= 0 && v < n) mesh.faces(f, k) = new_index[v];  // others: validate_mesh reports
    }
  }
  return n - num_kept;
}

namespace {

void check_options(const std::string& name, const MeshLoadOptions& options) {
  if (!std::isfinite(options.scale) || options.scale <= 0.0) {
    fail(name, fmt::format("scale must be finite and > 0, got {}", options.scale));
  }
  if (!std::isfinite(options.weld_tolerance) || options.weld_tolerance < 0.0) {
    fail(name,
         fmt::format("weld_tolerance must be finite and >= 0 m, got {}", options.weld_tolerance));
  }
}

// The formats assimp reads for hood_cloth (their extensions); OBJ and PLY have the project's
// own readers (read_obj.h, read_ply.h).
constexpr const char* kAssimpFormats[] = {"stl", "dae", "gltf", "glb"};

bool is_assimp_format(const std::string& extension) {
  return std::any_of(std::begin(kAssimpFormats), std::end(kAssimpFormats),
                     [&](const char* f) { return detail::iequals(extension, f); });
}

void configure(Assimp::Importer& importer) {
  // Keep the file's axes: assimp would otherwise rotate a Z_UP COLLADA file into Y-up.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // Only the readers of kAssimpFormats stay: assimp tries every reader it has on a file whose
  // format it guesses from the content, and fuzz_mesh found its OBJ reader crashing and its
  // Quick3D reader asking for 2 TB. UnregisterLoader hands the reader back (it does not delete).
  std::vector<Assimp::BaseImporter*> unused;
  for (size_t i = 0; i < importer.GetImporterCount(); ++i) {
    const aiImporterDesc* info = importer.GetImporterInfo(i);
    bool keep = false;
    if (info != nullptr && info->mFileExtensions != nullptr) {
      std::istringstream extensions(info->mFileExtensions);  // space-separated
      for (std::string e; extensions >> e;) keep = keep || is_assimp_format(e);
    }
    if (!keep) unused.push_back(importer.GetImporter(i));
  }
  for (Assimp::BaseImporter* reader : unused) {
    if (reader != nullptr && importer.UnregisterLoader(reader) == aiReturn_SUCCESS) delete reader;
  }
}

// Reading: ValidateDataStructure rejects, among others, face indices out of range, which a
// reader may let through and the later steps would follow.
constexpr unsigned kReadFlags = aiProcess_ValidateDataStructure;
// Then, once the primitive types are repaired (below): JoinIdenticalVertices only merges corners
// equal in every attribute (normal, UV, ...); the weld in mesh_from_scene merges by position.
constexpr unsigned kPostProcessFlags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices;

/// Post-processes a scene assimp has read. assimp 5.2's readers can leave faces of no indices
/// (its PLY reader did on a malformed face list) and flag polygons that are not there; its
/// Triangulate step then fails an assertion that aborts the process. So faces without indices are
/// an error (MeshError naming `name`) and each mesh's primitive types are recomputed from its faces
/// first. Returns null (the reason in the importer) when post-processing fails.
const aiScene* post_process(Assimp::Importer& importer, const std::string& name) {
  // The scene belongs to the importer, which hands it out const only to keep callers from
  // freeing it; editing its flags in place is how post-processing steps work too.
  aiScene* scene = const_cast<aiScene*>(importer.GetScene());
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    aiMesh* mesh = scene->mMeshes[m];
    if (mesh == nullptr) continue;
    unsigned types = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const unsigned n = mesh->mFaces[f].mNumIndices;
      if (n == 0) fail(name, fmt::format("face {} of mesh {} has no vertex indices", f, m));
      types |= n == 1   ? aiPrimitiveType_POINT
               : n == 2 ? aiPrimitiveType_LINE
               : n == 3 ? aiPrimitiveType_TRIANGLE
                        : aiPrimitiveType_POLYGON;
    }
    mesh->mPrimitiveTypes = types;
  }
  return importer.ApplyPostProcessing(kPostProcessFlags);
}

/// `vertices` (file units) and `triangles` as a mesh: scaled, welded and (with
/// options.validate) validated as `name`.
TriMesh finish_mesh(const std::vector<Vec3>& vertices,
                    const std::vector<std::array<int, 3>>& triangles, const std::string& name,
                    const MeshLoadOptions& options) {
  if (triangles.empty()) {
    fail(name, "no triangles in the file (points and lines are ignored)");
  }

  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (size_t v = 0; v < vertices.size(); ++v) {
    mesh.vertices.row(v) = options.scale * vertices[v].transpose();
  }
  mesh.faces.resize(static_cast<Eigen::Index>(triangles.size()), 3);
  for (size_t f = 0; f < triangles.size(); ++f) {
    mesh.faces.row(f) << triangles[f][0], triangles[f][1], triangles[f][2];
  }
  weld_vertices(mesh, options.weld_tolerance);
  if (!options.validate) return mesh;

  if (options.validation.remove_degenerate) {
    // A triangle with two corners within the weld tolerance has zero area at that tolerance.
    int kept = 0;
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const auto t = mesh.faces.row(f);
      if (t[0] != t[1] && t[1] != t[2] && t[2] != t[0]) mesh.faces.row(kept++) = t;
    }
    mesh.faces.conservativeResize(kept, 3);
    if (kept == 0) fail(name, "no triangles left: welding collapsed them all");
  }
  validate_mesh(mesh, name, options.validation);
  return mesh;
}

/// The triangles of a parsed scene, as finish_mesh() makes them.
TriMesh mesh_from_scene(const aiScene& scene, const std::string& name,
                        const MeshLoadOptions& options) {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
  if (scene.mRootNode != nullptr) {
    collect(scene, *scene.mRootNode, Eigen::Matrix4d::Identity(), name, vertices, triangles);
  }
  return finish_mesh(vertices, triangles, name, options);
}

/// Why assimp read nothing: its reason, and the formats there are when `format` is none of them.
std::string parse_failure(const Assimp::Importer& importer, const std::string& format) {
  std::string why = fmt::format("cannot parse: {}", importer.GetErrorString());
  if (!is_assimp_format(format)) {
    why += fmt::format(
        " ({}: hood_cloth reads OBJ, PLY, STL, COLLADA .dae and glTF .gltf/.glb)",
        format.empty() ? std::string("no format given") : fmt::format("format '{}'", format));
  }
  return why;
}

/// The little-endian 32-bit unsigned integer at `data + at` (GLB's byte order).
std::uint32_t read_u32le(const char* data, size_t at) {
  std::uint32_t v = 0;
  for (int b = 3; b >= 0; --b) v = (v << 8) | static_cast<unsigned char>(data[at + b]);
  return v;
}

/// Whether `data` starts with the magic number of a binary glTF (GLB).
bool is_glb(const char* data, size_t size) {
  return size >= 4 && std::memcmp(data, "glTF", 4) == 0;
}

/// Checks the header and chunk lengths of a binary glTF (GLB) of `size` bytes before assimp reads
/// it: assimp 5.2 allocates whatever a chunk header claims (fuzz_mesh: 1.6 GB for a file of 798
/// bytes). Throws MeshError naming `name`.
void check_glb(const char* data, size_t size, const std::string& name) {
  const auto u32 = [&](size_t at) { return read_u32le(data, at); };
  const auto bad = [&](const std::string& why) { fail(name, "malformed GLB: " + why); };
  if (size < 12) bad(fmt::format("{} bytes, shorter than the 12-byte header", size));
  const std::uint32_t version = u32(4), length = u32(8);
  if (length > size) bad(fmt::format("the header says {} bytes, the file has {}", length, size));
  if (version == 1) {
    if (length < 20)
      bad(fmt::format("{} bytes, shorter than the 20-byte version 1 header", length));
    if (u32(12) > length - 20) {
      bad(fmt::format("JSON content of {} bytes past the {} bytes", u32(12), length));
    }
    return;
  }
  if (version != 2) bad(fmt::format("version {} (assimp reads 1 and 2)", version));
  size_t at = 12;
  int chunk = 0;
  for (; at < length; ++chunk) {
    if (length - at < 8)
      bad(fmt::format("chunk {} at byte {}: its header runs past the end", chunk, at));
    const std::uint32_t n = u32(at);
    if (n > length - at - 8) {
      bad(fmt::format("chunk {} at byte {} claims {} bytes, {} are left", chunk, at, n,
                      length - at - 8));
    }
    at += 8 + static_cast<size_t>(n);
  }
  if (chunk == 0) bad("no JSON chunk");
}

/// The JSON chunk of a GLB that check_glb() accepted.
std::string_view glb_json(const char* data) {
  return std::string_view(data + 20, read_u32le(data, 12));
}

/// Checks what assimp 5.2's glTF 2.0 reader takes on trust in the JSON of a glTF file (`text`):
/// every mesh primitive has a POSITION accessor, its indices (if any) an accessor, both in
/// range, and as many vertices as its mode needs (1 point, 2 for lines, 3 for triangles):
/// assimp computes a line strip's count - 1 segments, a triangle strip's count - 2, unsigned,
/// and fuzz_mesh made it allocate 64 GiB for a line strip of no vertices. With `must_be_gltf`
/// (a GLB's JSON chunk, a file named or hinted glTF) text that is not JSON (UTF-8, as glTF
/// requires) is an error too; otherwise text that is not a glTF 2.0 document is left to assimp.
/// Throws MeshError naming `name`.
void check_gltf_json(std::string_view text, const std::string& name, bool must_be_gltf) {
  using nlohmann::json;
  const json doc = json::parse(text.begin(), text.end(), nullptr, false);
  if (doc.is_discarded() && must_be_gltf) {
    fail(name, "malformed glTF: not a JSON document (glTF is UTF-8 JSON)");
  }
  if (!doc.is_object() || !doc.contains("asset") || !doc.contains("meshes")) return;
  const json& asset = doc["asset"];
  if (!asset.is_object() || !asset.contains("version") || !asset["version"].is_string() ||
      asset["version"].get<std::string>().rfind('2', 0) != 0) {
    return;  // glTF 1.0 names its accessors by string
  }
  const auto bad = [&](const std::string& why) { fail(name, "malformed glTF: " + why); };
  const json& meshes = doc["meshes"];
  const json accessors = doc.contains("accessors") ? doc["accessors"] : json::array();
  if (!meshes.is_array() || !accessors.is_array()) bad("'meshes' and 'accessors' must be arrays");
  // The vertex count of the accessor at `ref` (a primitive's attribute), checked.
  const auto count_of = [&](const json& ref, const std::string& what) -> std::uint64_t {
    if (!ref.is_number_unsigned() || ref.get<std::uint64_t>() >= accessors.size()) {
      bad(fmt::format("{} is not an accessor index below {}", what, accessors.size()));
    }
    const json& accessor = accessors[ref.get<size_t>()];
    if (!accessor.is_object() || !accessor.contains("count") ||
        !accessor["count"].is_number_unsigned()) {
      bad(fmt::format("accessor {} of {} has no unsigned 'count'", ref.get<size_t>(), what));
    }
    return accessor["count"].get<std::uint64_t>();
  };
  static constexpr int kMinVertices[] = {1, 2, 2, 2, 3, 3, 3};  // by mode 0 - 6
  for (size_t m = 0; m < meshes.size(); ++m) {
    const json& mesh = meshes[m];
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) {
      bad(fmt::format("mesh {} has no 'primitives' array", m));
    }
    const json& primitives = mesh["primitives"];
    for (size_t p = 0; p < primitives.size(); ++p) {
      const json& primitive = primitives[p];
      const std::string where = fmt::format("mesh {} primitive {}", m, p);
      if (!primitive.is_object() || !primitive.contains("attributes") ||
          !primitive["attributes"].is_object() || !primitive["attributes"].contains("POSITION")) {
        bad(where + " has no POSITION attribute");
      }
      const json mode_value = primitive.contains("mode") ? primitive["mode"] : json(4);
      if (!mode_value.is_number_integer() || mode_value.get<std::int64_t>() < 0 ||
          mode_value.get<std::int64_t>() > 6) {
        bad(where + ": 'mode' must be 0 - 6");
      }
      const auto mode = static_cast<int>(mode_value.get<std::int64_t>());
      std::uint64_t count = count_of(primitive["attributes"]["POSITION"], where + " POSITION");
      if (primitive.contains("indices")) count = count_of(primitive["indices"], where + " indices");
      if (count < static_cast<std::uint64_t>(kMinVertices[mode])) {
        bad(fmt::format("{}: mode {} needs at least {} vertices, it has {}", where, mode,
                        kMinVertices[mode], count));
      }
    }
  }
}

/// Which reader a file goes to.
enum class Reader { kPly, kObj, kAssimp };

/// The reader of a file whose first bytes are `head` (the whole file, or at least its first
/// kSniffBytes) and whose format hint (an extension without the dot) is `format`: PLY by its magic
/// number whatever the hint, then PLY or OBJ by the hint, then, with no hint or one not of
/// kAssimpFormats, OBJ by its first statement; assimp for everything else (which guesses among
/// kAssimpFormats by the content when the hint is none of them).
Reader pick_reader(const char* head, size_t size, const std::string& format) {
  if (detail::ply_magic_offset(head, size) != std::string::npos) return Reader::kPly;
  if (detail::is_ply_extension(format)) return Reader::kPly;
  if (detail::is_obj_extension(format)) return Reader::kObj;
  if (!is_assimp_format(format) && detail::looks_like_obj(head, size)) return Reader::kObj;
  return Reader::kAssimp;
}

// Enough of a file for pick_reader(): an OBJ's first statement comes after its comments, which
// exporters keep to a few lines.
constexpr size_t kSniffBytes = 64 * 1024;

/// A PLY or OBJ file held in memory, read by the project's readers (read_ply.h, read_obj.h).
TriMesh mesh_from_own_reader(Reader reader, const char* data, size_t size, const std::string& name,
                             const MeshLoadOptions& options) {
  const detail::FileTriangles file = reader == Reader::kPly ? detail::read_ply(data, size, name)
                                                            : detail::read_obj(data, size, name);
  return finish_mesh(file.vertices, file.triangles, name, options);
}

}  // namespace

TriMesh load_mesh(const std::string& path, const MeshLoadOptions& options) {
  check_options(path, options);
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) fail(path, "file does not exist");
  if (!std::filesystem::is_regular_file(status)) fail(path, "not a regular file");
  const std::string dot_extension = std::filesystem::path(path).extension().string();
  const std::string extension = dot_extension.empty() ? "" : dot_extension.substr(1);
  {
    // PLY and OBJ files are read whole by the project's readers; the first bytes tell.
    std::ifstream in(path, std::ios::binary);
    std::string bytes(kSniffBytes, '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    bytes.resize(static_cast<size_t>(in.gcount()));
    if (in.bad()) fail(path, "cannot read the file");
    const Reader reader = pick_reader(bytes.data(), bytes.size(), extension);
    const bool glb = is_glb(bytes.data(), bytes.size());
    if (reader != Reader::kAssimp || glb) {
      bytes.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      if (in.bad()) fail(path, "cannot read the file");
      if (reader != Reader::kAssimp) {
        return mesh_from_own_reader(reader, bytes.data(), bytes.size(), path, options);
      }
      // A binary glTF holds its buffers: read from memory once its chunks are checked.
      return load_mesh_from_memory(bytes.data(), bytes.size(), "glb", path, options);
    }
    if (detail::iequals(extension, "gltf")) {
      bytes.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      if (in.bad()) fail(path, "cannot read the file");
      check_gltf_json(bytes, path, true);  // assimp reads it again, with its external buffers
    }
  }
  Assimp::Importer importer;
  configure(importer);
  const aiScene* scene = importer.ReadFile(path, kReadFlags);
  if (scene != nullptr) scene = post_process(importer, path);
  if (scene == nullptr) fail(path, parse_failure(importer, extension));
  return mesh_from_scene(*scene, path, options);
}

TriMesh load_mesh_from_memory(const void* data, size_t size, const std::string& format,
                              const std::string& name, const MeshLoadOptions& options) {
  check_options(name, options);
  if (size == 0) fail(name, "no bytes");
  // assimp takes the format hint as a bare extension of limited length.
  if (format.size() > 16 ||
      !std::all_of(format.begin(), format.end(), [](char c) { return std::isalnum(c & 0xff); })) {
    fail(name,
         fmt::format("invalid format hint '{}' (an extension such as obj, ply, stl)", format));
  }
  const char* bytes = static_cast<const char*>(data);
  const Reader reader = pick_reader(bytes, std::min(size, kSniffBytes), format);
  if (reader != Reader::kAssimp) return mesh_from_own_reader(reader, bytes, size, name, options);
  // assimp tells a binary glTF by its hint only, not by its magic number.
  const bool glb = is_glb(bytes, size);
  if (glb) {
    check_glb(bytes, size, name);
    check_gltf_json(glb_json(bytes), name, true);
  } else if (format.empty() || detail::iequals(format, "gltf")) {
    check_gltf_json(std::string_view(bytes, size), name, !format.empty());
  }
  const std::string hint = format.empty() && glb ? "glb" : format;
  Assimp::Importer importer;
  configure(importer);
  const aiScene* scene = importer.ReadFileFromMemory(data, size, kReadFlags, hint.c_str());
  if (scene != nullptr) scene = post_process(importer, name);
  if (scene == nullptr) fail(name, parse_failure(importer, hint));
  return mesh_from_scene(*scene, name, options);
}

}  // namespace hood_cloth
