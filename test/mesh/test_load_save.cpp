#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "mesh_test_util.h"

namespace hood_cloth {
namespace {

using test::concat;
using test::cube;
using test::expect_mesh_error;
using test::expect_same_surface;
using test::grid;
using test::square;
using test::TempDir;

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A wavy 3 x 2 grid, so that no coordinate is round and the surface is not flat.
TriMesh wavy() {
  TriMesh m = grid(3, 2, 0.137);
  for (int v = 0; v < m.num_vertices(); ++v) m.vertices(v, 2) = 0.01 * std::sin(3.0 * v);
  return m;
}

TEST(SaveLoad, ObjRoundTripKeepsOrderAndFullPrecision) {
  TempDir dir;
  const TriMesh m = wavy();
  const std::string path = dir.file("wavy.obj");
  save_mesh(m, path);
  // The text holds the exact doubles, in order.
  std::istringstream text(read_all(path));
  std::string line;
  int v = 0, f = 0;
  while (std::getline(text, line)) {
    std::istringstream words(line);
    std::string tag;
    words >> tag;
    if (tag == "v") {
      double x, y, z;
      words >> x >> y >> z;
      ASSERT_LT(v, m.num_vertices());
      EXPECT_EQ(x, m.vertices(v, 0));
      EXPECT_EQ(y, m.vertices(v, 1));
      EXPECT_EQ(z, m.vertices(v, 2));
      ++v;
    } else if (tag == "f") {
      int a, b, c;
      words >> a >> b >> c;
      ASSERT_LT(f, m.num_faces());
      EXPECT_EQ(Eigen::RowVector3i(a - 1, b - 1, c - 1), m.faces.row(f));
      ++f;
    }
  }
  EXPECT_EQ(v, m.num_vertices());
  EXPECT_EQ(f, m.num_faces());
  expect_same_surface(load_mesh(path), m);
}

TEST(SaveLoad, BinaryStlRoundTripRewelds) {
  TempDir dir;
  const TriMesh m = wavy();
  const std::string path = dir.file("wavy.STL");  // extensions are case-insensitive
  save_mesh(m, path);
  const std::string bytes = read_all(path);
  ASSERT_EQ(bytes.size(), 84u + 50u * m.num_faces());
  EXPECT_NE(bytes.substr(0, 5), "solid");  // or readers would take it for ASCII
  std::uint32_t count;
  std::memcpy(&count, bytes.data() + 80, 4);
  EXPECT_EQ(count, static_cast<std::uint32_t>(m.num_faces()));
  // STL stores three corners per facet: the 12 vertices come back only through welding.
  expect_same_surface(load_mesh(path), m);
}

TEST(SaveLoad, AsciiPlyRoundTrip) {
  TempDir dir;
  const TriMesh m = wavy();
  const std::string path = dir.file("wavy.ply");
  save_mesh(m, path);
  EXPECT_EQ(read_all(path).rfind("ply\nformat ascii 1.0\n", 0), 0u);
  expect_same_surface(load_mesh(path), m);
}

TEST(SaveLoad, ClosedCubeRoundTripsThroughEveryWriter) {
  TempDir dir;
  for (const char* name : {"cube.obj", "cube.stl", "cube.ply"}) {
    const std::string path = dir.file(name);
    save_mesh(cube(), path);
    const TriMesh loaded = load_mesh(path);
    expect_same_surface(loaded, cube());
    EXPECT_EQ(build_topology(loaded).interior_edges.size(), 18u) << name;
  }
}

TEST(LoadMesh, AsciiStl) {
  TempDir dir;
  const std::string path = dir.write("square.stl", R"(solid square
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 0 0
      vertex 1 1 0
    endloop
  endfacet
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 1 0
      vertex 0 1 0
    endloop
  endfacet
endsolid square
)");
  expect_same_surface(load_mesh(path), square());
}

TEST(LoadMesh, PlyQuadIsTriangulated) {
  TempDir dir;
  const std::string path = dir.write("quad.ply", R"(ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
4 0 1 2 3
)");
  const TriMesh m = load_mesh(path);
  EXPECT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(m.num_faces(), 2);
  EXPECT_NEAR(triangle_areas(m.vertices, m.faces).sum(), 1.0, 1e-12);
  EXPECT_GT(vertex_normals(m.vertices, m.faces)(0, 2), 0.99);  // winding kept
}

/// The unit square as an OBJ file with a normal and a texture coordinate per corner, so that
/// no two corners are identical in every attribute.
TEST(LoadMesh, ObjVerticesSplitByNormalsAndUvsAreWelded) {
  const TriMesh c = cube();
  std::string obj;
  for (int v = 0; v < 8; ++v) {
    obj += "v " + std::to_string(c.vertices(v, 0)) + " " + std::to_string(c.vertices(v, 1)) + " " +
           std::to_string(c.vertices(v, 2)) + "\n";
  }
  obj += "vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 0 1 0\nvn -1 0 0\nvn 1 0 0\n";
  for (int f = 0; f < 12; ++f) {
    for (int k = 0; k < 3; ++k) obj += "vt " + std::to_string(0.01 * (3 * f + k)) + " 0.5\n";
  }
  for (int f = 0; f < 12; ++f) {  // triangles 2s and 2s+1 are side s
    obj += "f";
    for (int k = 0; k < 3; ++k) {
      obj += " " + std::to_string(c.faces(f, k) + 1) + "/" + std::to_string(3 * f + k + 1) + "/" +
             std::to_string(f / 2 + 1);
    }
    obj += "\n";
  }
  TempDir dir;
  const std::string path = dir.write("split.obj", obj);
  const TriMesh m = load_mesh(path);
  EXPECT_EQ(m.num_vertices(), 8);  // 36 distinct corners without the weld
  expect_same_surface(m, c);
  EXPECT_EQ(build_topology(m).num_components, 1);
}

/// Two unit squares side by side, the second one's shared corners offset by 1e-5 m.
std::string near_miss_obj() {
  return "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
         "v 1.00001 0 0\nv 2 0 0\nv 2 1 0\nv 1.00001 1 0\n"
         "f 1 2 3 4\nf 5 6 7 8\n";
}

TEST(LoadMesh, WeldToleranceDecidesWhatIsOneVertex) {
  TempDir dir;
  const std::string path = dir.write("near.obj", near_miss_obj());
  const TriMesh apart = load_mesh(path);
  EXPECT_EQ(apart.num_vertices(), 8);
  EXPECT_EQ(build_topology(apart).num_components, 2);
  MeshLoadOptions options;
  options.weld_tolerance = 1e-4;
  const TriMesh joined = load_mesh(path, options);
  EXPECT_EQ(joined.num_vertices(), 6);
  EXPECT_EQ(build_topology(joined).num_components, 1);
}

TEST(LoadMesh, TrianglesCollapsedByWeldingAreDroppedOrRejected) {
  // A sliver (3, 2, 4) whose corner 4 lies 1e-5 m from corner 3 (0-based).
  TempDir dir;
  const std::string path =
      dir.write("sliver.obj",
                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 1 0.00001\nf 1 2 3\nf 1 3 4\nf 4 3 5\n");
  MeshLoadOptions options;
  options.weld_tolerance = 1e-4;
  expect_same_surface(load_mesh(path, options), square());
  options.validation.remove_degenerate = false;
  expect_mesh_error([&] { load_mesh(path, options); }, path, {"repeats vertex"});
}

TEST(LoadMesh, PolygonsTriangulatedPointsAndLinesDropped) {
  TempDir dir;
  const std::string path = dir.write(
      "mixed.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nv 6 6 6\nf 1 2 3 4\nl 5 6\np 5\n");
  for (const bool validate : {true, false}) {
    MeshLoadOptions options;
    options.validate = validate;
    const TriMesh m = load_mesh(path, options);
    // The line's vertices go with it, validated or not.
    EXPECT_EQ(m.num_vertices(), 4) << validate;
    EXPECT_EQ(m.num_faces(), 2) << validate;
    EXPECT_NEAR(triangle_areas(m.vertices, m.faces).sum(), 1.0, 1e-12);
  }
}

TEST(LoadMesh, ObjObjectsAreMerged) {
  TempDir dir;
  const std::string path = dir.write("two.obj",
                                     "o first\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n"
                                     "o second\nv 0 0 1\nv 1 0 1\nv 1 1 1\nf 4 5 6\n");
  const TriMesh m = load_mesh(path);
  EXPECT_EQ(m.num_vertices(), 6);
  EXPECT_EQ(m.num_faces(), 2);
  EXPECT_EQ(build_topology(m).num_components, 2);
}

TEST(LoadMesh, ScaleConvertsUnits) {
  TempDir dir;
  const std::string path =
      dir.write("mm.obj", "v 0 0 0\nv 1000 0 0\nv 1000 1000 0\nv 0 1000 0\nf 1 2 3\nf 1 3 4\n");
  MeshLoadOptions options;
  options.scale = 1e-3;
  expect_same_surface(load_mesh(path, options), square());
}

/// A COLLADA file: the unit square in centimetres, placed by a node at (10, 20, 30) cm.
std::string collada(const std::string& up_axis) {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>)" +
         up_axis + R"(</up_axis></asset>
  <library_geometries>
    <geometry id="g" name="g"><mesh>
      <source id="g-pos"><float_array id="g-pos-a" count="12">0 0 0 1 0 0 1 1 0 0 1 0</float_array>
        <technique_common><accessor source="#g-pos-a" count="4" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="g-v"><input semantic="POSITION" source="#g-pos"/></vertices>
      <polylist count="1"><input semantic="VERTEX" source="#g-v" offset="0"/>
        <vcount>4</vcount><p>0 1 2 3</p></polylist>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s">
    <node id="n"><matrix>1 0 0 10 0 1 0 20 0 0 1 30 0 0 0 1</matrix>
      <instance_geometry url="#g"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
}

TEST(LoadMesh, ColladaUnitAndNodeTransformAppliedUpAxisNotRotated) {
  TriMesh expected = square();
  expected.vertices = 0.01 * expected.vertices;
  expected.vertices.rowwise() += Eigen::RowVector3d(0.1, 0.2, 0.3);
  TempDir dir;
  for (const std::string up : {"Z_UP", "Y_UP"}) {
    const std::string path = dir.write("square_" + up + ".dae", collada(up));
    expect_same_surface(load_mesh(path), expected, 1e-7);
  }
}

/// The glTF JSON of the unit square used by two nodes: one raised by 1 m, one scaled by 2
/// (both under a parent node). Its buffer is 4 float positions then 6 uint16 indices.
std::string gltf_json(
    const std::string& buffer,
    const std::string& nodes = R"([{"children": [1, 2]}, {"mesh": 0, "translation": [0, 0, 1]},
                                   {"mesh": 0, "scale": [2, 2, 2]}])") {
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
 "nodes": )" +
         nodes + R"(,
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
 "buffers": [)" +
         buffer + R"(],
 "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48, "target": 34962},
                 {"buffer": 0, "byteOffset": 48, "byteLength": 12, "target": 34963}],
 "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                "min": [0, 0, 0], "max": [1, 1, 0]},
               {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}]})";
}

std::string gltf_buffer() {
  const float positions[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const std::uint16_t indices[6] = {0, 1, 2, 0, 2, 3};
  std::string bytes(60, '\0');
  std::memcpy(bytes.data(), positions, 48);  // glTF is little-endian, as is this host
  std::memcpy(bytes.data() + 48, indices, 12);
  return bytes;
}

TriMesh two_placed_squares() {
  TriMesh raised = square();
  raised.vertices.col(2).array() += 1.0;
  TriMesh scaled = square();
  scaled.vertices *= 2.0;
  return concat(raised, scaled);
}

TEST(LoadMesh, GltfNodeTransformsApplyToEveryInstance) {
  TempDir dir;
  dir.write("square.bin", gltf_buffer());
  const std::string path =
      dir.write("squares.gltf", gltf_json(R"({"uri": "square.bin", "byteLength": 60})"));
  const TriMesh m = load_mesh(path);
  expect_same_surface(m, two_placed_squares());
  EXPECT_EQ(build_topology(m).num_components, 2);
}

TEST(LoadMesh, MirroringNodeKeepsTheWindingSide) {
  TempDir dir;
  dir.write("square.bin", gltf_buffer());
  const std::string path =
      dir.write("mirrored.gltf", gltf_json(R"({"uri": "square.bin", "byteLength": 60})",
                                           R"([{"mesh": 0, "scale": [-1, 1, 1]}])"));
  TriMesh expected = square();
  expected.vertices.col(0) *= -1.0;
  expected.faces.col(1).swap(expected.faces.col(2));
  const TriMesh m = load_mesh(path);
  expect_same_surface(m, expected);
  // The file's triangles face +z; mirrored in x they still do.
  EXPECT_GT(vertex_normals(m.vertices, m.faces)(0, 2), 0.99);
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>((v >> (8 * b)) & 0xFF));
}

TEST(LoadMesh, GlbBinaryContainer) {
  std::string json = gltf_json(R"({"byteLength": 60})");
  json.resize((json.size() + 3) / 4 * 4, ' ');  // chunks are 4-byte aligned
  const std::string bin = gltf_buffer();
  std::string glb = "glTF";
  put_u32(glb, 2);
  put_u32(glb, static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  put_u32(glb, static_cast<std::uint32_t>(json.size()));
  glb += "JSON" + json;
  put_u32(glb, static_cast<std::uint32_t>(bin.size()));
  glb += std::string("BIN\0", 4) + bin;
  TempDir dir;
  const std::string path = dir.write("squares.glb", glb);
  expect_same_surface(load_mesh(path), two_placed_squares());
  // In memory with no format hint, the magic number tells.
  expect_same_surface(load_mesh_from_memory(glb.data(), glb.size(), "", "mem"),
                      two_placed_squares());
}

// assimp 5.2 allocates whatever a GLB chunk header claims: fuzz_mesh made it ask for 1.6 GB
// (fuzz/corpus/mesh/regress_glb_chunk_length_1_6gb). The header and chunks are checked first.
TEST(LoadMesh, GlbHeadersAndChunkLengthsAreChecked) {
  std::string json = gltf_json(R"({"byteLength": 60})");
  json.resize((json.size() + 3) / 4 * 4, ' ');
  const std::string bin = gltf_buffer();
  const auto glb = [&](std::uint32_t version, std::uint32_t length, std::uint32_t json_length) {
    std::string out = "glTF";
    put_u32(out, version);
    put_u32(out, length);
    put_u32(out, json_length);
    out += "JSON" + json;
    put_u32(out, static_cast<std::uint32_t>(bin.size()));
    return out + std::string("BIN\0", 4) + bin;
  };
  const auto total = static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size());
  const auto json_size = static_cast<std::uint32_t>(json.size());
  const auto error = [](const std::string& bytes, const std::vector<std::string>& parts) {
    expect_mesh_error([&] { load_mesh_from_memory(bytes.data(), bytes.size(), "", "mem"); }, "mem",
                      parts);
  };
  error(glb(2, total, 0x6C6F633C), {"malformed GLB: chunk 0 at byte 12 claims 1819239228 bytes, "});
  error(glb(2, total + 1, json_size), {"the header says " + std::to_string(total + 1)});
  error(glb(3, total, json_size), {"version 3"});
  error(glb(2, total, json_size).substr(0, 10), {"shorter than the 12-byte header"});
  TempDir dir;
  const std::string path = dir.write("lying.glb", glb(2, total, json_size + 4));
  expect_mesh_error([&] { load_mesh(path); }, path, {"malformed GLB: chunk 1 at byte"});

  error(test::fuzz_mesh_input("regress_glb_chunk_length_1_6gb"), {"malformed GLB"});
}

// assimp 5.2's glTF reader computes a line strip's count - 1 segments and a triangle strip's
// count - 2 unsigned: fuzz_mesh made it allocate 64 GiB for a line strip without vertices
// (fuzz/corpus/mesh/regress_glb_line_strip_no_vertices). Primitives are checked first.
TEST(LoadMesh, GltfPrimitivesAreCheckedBeforeAssimpReadsThem) {
  const std::string buffer = R"({"uri": "square.bin", "byteLength": 60})";
  const auto with = [&](const std::string& primitive) {
    std::string json = gltf_json(buffer);
    const std::string original = R"({"attributes": {"POSITION": 0}, "indices": 1, "mode": 4})";
    json.replace(json.find(original), original.size(), primitive);
    return json;
  };
  TempDir dir;
  dir.write("square.bin", gltf_buffer());
  const auto error = [&](const std::string& primitive, const std::string& part) {
    const std::string path = dir.write("bad.gltf", with(primitive));
    expect_mesh_error([&] { load_mesh(path); }, path, {"malformed glTF: mesh 0 primitive 0", part});
  };
  error(R"({"attributes": {"NORMAL": 0}, "mode": 3})", "has no POSITION attribute");
  error(R"({"attributes": {"POSITION": 7}})", "POSITION is not an accessor index below 2");
  error(R"({"attributes": {"POSITION": 0}, "indices": -1})", "indices is not an accessor index");
  error(R"({"attributes": {"POSITION": 0}, "mode": 9})", "'mode' must be 0 - 6");
  // Two vertices make no triangle strip (count 2: assimp would make 2^32 - 1 faces of it).
  std::string json = with(R"({"attributes": {"POSITION": 0}, "mode": 5})");
  json.replace(json.find(R"("count": 4)"), 10, R"("count": 2)");
  const std::string strip = dir.write("strip.gltf", json);
  expect_mesh_error([&] { load_mesh(strip); }, strip,
                    {"mode 5 needs at least 3 vertices, it has 2"});
  // The same check in memory (no hint: the content tells) and inside a GLB.
  const std::string no_position = with(R"({"attributes": {"NORMAL": 0}})");
  expect_mesh_error(
      [&] { load_mesh_from_memory(no_position.data(), no_position.size(), "", "mem"); }, "mem",
      {"has no POSITION attribute"});
  const std::string glb = test::fuzz_mesh_input("regress_glb_line_strip_no_vertices");
  ASSERT_GT(glb.size(), 20u + 0x230);
  expect_mesh_error([&] { load_mesh_from_memory(glb.data(), glb.size(), "", "mem"); }, "mem",
                    {"malformed glTF: not a JSON document"});  // its keys are not UTF-8
  std::string fixed = glb;
  for (size_t i = 20; i < 20 + 0x230; ++i) {  // its JSON chunk (560 bytes), UTF-8 now
    if (static_cast<unsigned char>(fixed[i]) >= 0x80) fixed[i] = 'x';
  }
  expect_mesh_error([&] { load_mesh_from_memory(fixed.data(), fixed.size(), "", "mem"); }, "mem",
                    {"malformed glTF: mesh 0 primitive 0 has no POSITION attribute"});
}

TEST(LoadMesh, FailsOnMissingFile) {
  TempDir dir;
  const std::string path = dir.file("absent.obj");
  expect_mesh_error([&] { load_mesh(path); }, path, {"does not exist"});
}

TEST(LoadMesh, FailsOnDirectory) {
  TempDir dir;
  const std::string path = dir.file("folder.obj");
  std::filesystem::create_directory(path);
  expect_mesh_error([&] { load_mesh(path); }, path, {"not a regular file"});
}

TEST(LoadMesh, FailsOnUnparseableFile) {
  TempDir dir;
  for (const char* name : {"garbage.ply", "garbage.stl"}) {
    const std::string path = dir.write(name, "this is not a mesh\n\x01\x02\x03 at all, really\n");
    expect_mesh_error([&] { load_mesh(path); }, path, {"cannot parse"});
  }
}

// Found by fuzz_mesh: assimp's PLY reader never returned on an "element" line without a name
// (and reserves what a header's counts claim); the header is checked before assimp sees it.
TEST(LoadMesh, MalformedPlyHeaderIsAnErrorNotAHang) {
  TempDir dir;
  const std::string path = dir.write("hang.ply", "ply\nformat ascii 1.0\nelement\n");
  expect_mesh_error([&] { load_mesh(path); }, path, {"malformed PLY header, line 3"});
  // assimp takes the magic number in any case ("Ply" hung as well).
  const std::string upper = dir.write("HANG.PLY", "Ply\nformat ascii 1.0\nelement\n");
  expect_mesh_error([&] { load_mesh(upper); }, upper, {"malformed PLY header, line 3"});
  const std::string bytes = "ply\nformat ascii 1.0\nelement\nend_header\n";
  expect_mesh_error([&] { load_mesh_from_memory(bytes.data(), bytes.size(), "ply", "msg"); }, "msg",
                    {"malformed PLY header", "element NAME COUNT"});
  const std::string unterminated = "ply\nformat ascii 1.0\nelement vertex 1\n";
  expect_mesh_error(
      [&] { load_mesh_from_memory(unterminated.data(), unterminated.size(), "", "msg"); }, "msg",
      {"no end_header"});
}

// Found by fuzz_mesh: assimp's line reader skips blank lines before the magic number, and its PLY
// reader then never returned on a header with no end_header; the check skips them too.
TEST(LoadMesh, PlyHeaderAfterBlankLinesIsCheckedToo) {
  const std::string hang =
      "\nply\nformat ascii 2.0\nc2l ent hoh ascii 1.0\ncomment \xbe";  // the fuzzer's input
  expect_mesh_error([&] { load_mesh_from_memory(hang.data(), hang.size(), "", "msg"); }, "msg",
                    {"malformed PLY header, line 3", "unknown keyword 'c2l'"});
  TempDir dir;
  const std::string path = dir.write("blank_first.ply", "\r\n\nply\nformat ascii 1.0\nelement\n");
  expect_mesh_error([&] { load_mesh(path); }, path, {"malformed PLY header, line 3"});
  const std::string far = dir.write("far.ply", std::string(5000, '\n') + "ply\nformat ascii 1.0\n");
  expect_mesh_error([&] { load_mesh(far); }, far, {"malformed PLY header", "no end_header"});
  // A well-formed PLY after a blank line still loads.
  const std::string ok =
      "\nply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(load_mesh_from_memory(ok.data(), ok.size(), "ply", "ok").num_faces(), 1);
}

TEST(LoadMesh, PlyCountsBeyondTheFileAreAnError) {
  TempDir dir;
  const std::string path =
      dir.write("lying.ply",
                "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
                "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                "property list uchar int vertex_indices\nend_header\n0123456789");
  expect_mesh_error([&] { load_mesh(path); }, path,
                    {"declares 4000000000 'vertex' elements", "10 bytes after it"});
}

// Found by fuzz_mesh: assimp's PLY reader passed a face naming vertex 20 of 3 through, and the
// loader indexed its vertex table with it (heap-buffer-overflow).
TEST(LoadMesh, FaceIndexOutOfRangeIsAnError) {
  TempDir dir;
  const std::string path = dir.write(
      "bad_index.ply",
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 20 1\n");
  expect_mesh_error([&] { load_mesh(path); }, path, {"out of range"});
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
  expect_mesh_error([&] { load_mesh_from_memory(obj.data(), obj.size(), "obj", "obj"); }, "obj",
                    {});
}

// Found by fuzz_mesh: for this PLY (a vertical tab joins two vertex lines, the third coordinate
// is called 'h') assimp's reader left a face of no indices flagged as a polygon, and its
// Triangulate step failed an assertion that aborted the process. PLY is read by read_ply() now;
// the guard on faces of no indices stays for the formats assimp reads.
TEST(LoadMesh, MisflaggedPolygonsDoNotAbort) {
  TempDir dir;
  const std::string body =
      "property list uchar int vertex_indices\nend_header\n0 0 0\v0.8 0 0\n0.5 0.5 0\n"
      "0 0.5 0\n3 0 1 2\n3 0 2 3\n";
  const std::string path = dir.write("misflagged.ply",
                                     "ply\nformat ascii 1.0\ncomment hood_cloth\nelement vertex 1\n"
                                     "property double x\nproperty double y\nproperty double h\n"
                                     "element face 1\n" +
                                         body);
  expect_mesh_error([&] { load_mesh(path); }, path, {"vertex element has no property 'z'"});
  const std::string with_z =
      dir.write("misflagged_z.ply",
                "ply\nformat ascii 1.0\ncomment hood_cloth\nelement vertex 1\n"
                "property double x\nproperty double y\nproperty double z\n"
                "element face 1\n" +
                    body);
  expect_mesh_error([&] { load_mesh(with_z); }, with_z,
                    {"malformed PLY body, line 11 ('face' element 0)",
                     "length of list 'vertex_indices' is not a non-negative integer: '0.8'"});
}

TEST(LoadMeshFromMemory, ReadsWhatLoadMeshReads) {
  TempDir dir;
  const TriMesh m = wavy();
  for (const char* ext : {"obj", "ply", "stl"}) {
    const std::string path = dir.file(std::string("wavy.") + ext);
    save_mesh(m, path);
    const std::string bytes = read_all(path);
    const TriMesh from_file = load_mesh(path);
    for (const std::string& hint : {std::string(ext), std::string()}) {
      const TriMesh from_memory = load_mesh_from_memory(bytes.data(), bytes.size(), hint, "mem");
      EXPECT_EQ(from_memory.vertices, from_file.vertices) << ext << " hint '" << hint << "'";
      EXPECT_EQ(from_memory.faces, from_file.faces) << ext << " hint '" << hint << "'";
    }
  }
  const std::string obj = read_all(dir.file("wavy.obj"));
  expect_mesh_error([&] { load_mesh_from_memory(obj.data(), 0, "obj", "empty"); }, "empty",
                    {"no bytes"});
  expect_mesh_error([&] { load_mesh_from_memory(obj.data(), obj.size(), ".obj", "dot"); }, "dot",
                    {"invalid format hint"});
  expect_mesh_error([&] { load_mesh_from_memory("garbage", 7, "stl", "junk"); }, "junk",
                    {"cannot parse"});
}

TEST(LoadMesh, FailsWithoutTriangles) {
  TempDir dir;
  const std::string path = dir.write("wire.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\np 1\n");
  expect_mesh_error([&] { load_mesh(path); }, path, {"no triangles"});
}

TEST(LoadMesh, ValidationFailureNamesTheFile) {
  TempDir dir;
  const std::string path = dir.write(
      "fin.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\nf 1 2 3\nf 1 3 4\nf 1 3 5\n");
  expect_mesh_error([&] { load_mesh(path); }, path, {"non-manifold"});
  MeshLoadOptions raw;
  raw.validate = false;
  EXPECT_EQ(load_mesh(path, raw).num_faces(), 3);
}

TEST(LoadMesh, FailsOnInvalidOptions) {
  TempDir dir;
  const std::string path = dir.write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  MeshLoadOptions options;
  options.scale = 0.0;
  expect_mesh_error([&] { load_mesh(path, options); }, path, {"scale"});
  options.scale = 1.0;
  options.weld_tolerance = -1.0;
  expect_mesh_error([&] { load_mesh(path, options); }, path, {"weld_tolerance"});
}

TEST(SaveMesh, FailsOnUnsupportedExtension) {
  TempDir dir;
  const std::string path = dir.file("square.xyz");
  expect_mesh_error([&] { save_mesh(square(), path); }, path, {"unsupported extension '.xyz'"});
}

TEST(SaveMesh, FailsOnUnwritablePath) {
  TempDir dir;
  const std::string path = dir.file("no_such_dir/square.obj");
  expect_mesh_error([&] { save_mesh(square(), path); }, path, {"cannot open for writing"});
}

TEST(SaveMesh, FailsOnInvalidMesh) {
  TempDir dir;
  const std::string path = dir.file("bad.ply");
  TriMesh m = square();
  m.vertices(1, 1) = std::numeric_limits<double>::quiet_NaN();
  expect_mesh_error([&] { save_mesh(m, path); }, path, {"vertex 1", "non-finite"});
  m = square();
  m.faces(0, 1) = 7;
  expect_mesh_error([&] { save_mesh(m, path); }, path, {"triangle 0", "out of range"});
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(WeldVertices, MergesWithinToleranceAcrossCellBoundaries) {
  TriMesh m;
  m.vertices.resize(5, 3);
  // 0 and 1 straddle 0, a cell boundary of the search grid; 2 is two tolerances away; 3 repeats
  // 2; 4 is within tolerance of 1, but 1 has joined 0, which is too far: 4 joins 2 (merging
  // compares with kept vertices only, so welds never chain).
  m.vertices << -0.25e-3, 0, 0, 0.25e-3, 0, 0, 2e-3, 0, 0, 2e-3, 0, 0, 1.2e-3, 0, 0;
  m.faces.resize(1, 3);
  m.faces << 1, 3, 4;
  EXPECT_EQ(weld_vertices(m, 1e-3), 3);
  ASSERT_EQ(m.num_vertices(), 2);
  EXPECT_EQ(m.vertices(0, 0), -0.25e-3);  // kept vertices keep their positions
  EXPECT_EQ(m.vertices(1, 0), 2e-3);
  EXPECT_EQ(m.faces.row(0), Eigen::RowVector3i(0, 1, 1));
}

// assimp reads dozens of formats and, given no format, tries every reader on the content:
// fuzz_mesh found its Quick3D reader asking for 2 TB (fuzz/corpus/mesh/regress_q3d_allocation_2tb)
// and its OBJ reader crashing. Only OBJ, PLY, STL, COLLADA and glTF are read; anything else is
// an error naming the formats there are.
TEST(LoadMesh, OnlyTheSupportedFormatsAreRead) {
  const std::string file = test::fuzz_mesh_input("regress_q3d_allocation_2tb");
  ASSERT_EQ(file.rfind("quick3ds", 0), 0u);
  expect_mesh_error(
      [&] { load_mesh_from_memory(file.data(), file.size(), "", "mem"); }, "mem",
      {"cannot parse", "no format given: hood_cloth reads OBJ, PLY, STL, COLLADA .dae"});
  TempDir dir;
  const std::string q3s = dir.write("model.q3s", file);
  expect_mesh_error([&] { load_mesh(q3s); }, q3s, {"format 'q3s': hood_cloth reads OBJ, PLY"});
  const std::string off = dir.write("square.off",
                                    "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
                                    "3 0 1 2\n3 0 2 3\n");
  expect_mesh_error([&] { load_mesh(off); }, off, {"format 'off'"});
}

TEST(WeldVertices, ZeroToleranceMergesOnlyIdenticalPositions) {
  TriMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 1, 2, 3, 1, 2, 3 + 1e-15, 1, 2, 3, std::nan(""), 0, 0;
  m.faces.resize(1, 3);
  m.faces << 0, 1, 2;
  EXPECT_EQ(weld_vertices(m, 0.0), 1);
  EXPECT_EQ(m.num_vertices(), 3);
  EXPECT_EQ(m.faces.row(0), Eigen::RowVector3i(0, 1, 0));
  EXPECT_TRUE(std::isnan(m.vertices(2, 0)));  // left for validate_mesh to report
  EXPECT_THROW(weld_vertices(m, -1.0), MeshError);
}

}  // namespace
}  // namespace hood_cloth
