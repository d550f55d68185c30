// save_mesh(): the three formats are simple enough to write directly, which keeps double
// precision in OBJ and PLY (assimp's exporters go through its 32-bit float scene).
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "hood_cloth/mesh/mesh.h"

namespace hood_cloth {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
  throw MeshError(fmt::format("{}: {}", path, reason));
}

void check_savable(const TriMesh& mesh, const std::string& path) {
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (!mesh.vertices.row(v).allFinite()) {
      fail(path, fmt::format("cannot save: vertex {} has a non-finite coordinate", v));
    }
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.faces(f, k) < 0 || mesh.faces(f, k) >= mesh.num_vertices()) {
        fail(path, fmt::format("cannot save: triangle {} references vertex {}, out of range "
                               "[0, {})",
                               f, mesh.faces(f, k), mesh.num_vertices()));
      }
    }
  }
}

// fmt's "{}" prints the shortest text that reads back as the same double, independent of the
// locale.
std::string obj_text(const TriMesh& mesh) {
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "# hood_cloth: {} vertices, {} triangles\n",
                 mesh.num_vertices(), mesh.num_faces());
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    fmt::format_to(std::back_inserter(out), "v {} {} {}\n", mesh.vertices(v, 0),
                   mesh.vertices(v, 1), mesh.vertices(v, 2));
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {  // OBJ indices are 1-based
    fmt::format_to(std::back_inserter(out), "f {} {} {}\n", mesh.faces(f, 0) + 1,
                   mesh.faces(f, 1) + 1, mesh.faces(f, 2) + 1);
  }
  return fmt::to_string(out);
}

std::string ply_text(const TriMesh& mesh) {
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out),
                 "ply\nformat ascii 1.0\ncomment hood_cloth\nelement vertex {}\n"
                 "property double x\nproperty double y\nproperty double z\nelement face {}\n"
                 "property list uchar int vertex_indices\nend_header\n",
                 mesh.num_vertices(), mesh.num_faces());
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    fmt::format_to(std::back_inserter(out), "{} {} {}\n", mesh.vertices(v, 0), mesh.vertices(v, 1),
                   mesh.vertices(v, 2));
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    fmt::format_to(std::back_inserter(out), "3 {} {} {}\n", mesh.faces(f, 0), mesh.faces(f, 1),
                   mesh.faces(f, 2));
  }
  return fmt::to_string(out);
}

// Binary STL is little-endian; bytes are written one by one so the host order does not matter.
void put_u32(std::string& out, std::uint32_t value) {
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>((value >> (8 * b)) & 0xFFu));
}

void put_float(std::string& out, double value) {
  const float f = static_cast<float>(value);
  std::uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  put_u32(out, bits);
}

std::string stl_bytes(const TriMesh& mesh) {
  std::string out;
  out.reserve(84 + 50 * static_cast<size_t>(mesh.num_faces()));
  // The header must not begin with "solid", which readers take for ASCII STL.
  std::string header = "hood_cloth binary STL";
  header.resize(80, ' ');
  out += header;
  put_u32(out, static_cast<std::uint32_t>(mesh.num_faces()));
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    Vec3 normal = (b - a).cross(c - a);
    const double len = normal.norm();
    normal = len > 0.0 ? Vec3(normal / len) : Vec3::Zero();
    for (int k = 0; k < 3; ++k) put_float(out, normal[k]);
    for (const Vec3* p : {&a, &b, &c}) {
      for (int k = 0; k < 3; ++k) put_float(out, (*p)[k]);
    }
    out.append(2, '\0');  // attribute byte count
  }
  return out;
}

}  // namespace

void save_mesh(const TriMesh& mesh, const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".obj" && ext != ".stl" && ext != ".ply") {
    fail(path,
         fmt::format("cannot save: unsupported extension '{}' (use .obj, .stl or .ply)", ext));
  }
  check_savable(mesh, path);
  const std::string data = ext == ".obj"   ? obj_text(mesh)
                           : ext == ".ply" ? ply_text(mesh)
                                           : stl_bytes(mesh);

  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) fail(path, fmt::format("cannot open for writing: {}", std::strerror(errno)));
  file.write(data.data(), static_cast<std::streamsize>(data.size()));
  file.close();
  if (!file) fail(path, "writing failed");
}

}  // namespace hood_cloth
