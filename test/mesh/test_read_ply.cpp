// The PLY reader behind load_mesh() (src/mesh/read_ply.cpp), through the public loaders.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "hood_cloth/mesh/mesh.h"
#include "mesh_test_util.h"

namespace hood_cloth {
namespace {

using test::expect_mesh_error;
using test::expect_same_surface;
using test::square;
using test::TempDir;

TriMesh from_bytes(const std::string& bytes, const std::string& hint = "ply") {
  return test::load_bytes(bytes, hint);
}

void expect_error(const std::string& bytes, const std::vector<std::string>& parts) {
  test::expect_bytes_error(bytes, "ply", parts);
}

const char* const kAsciiSquareHeader =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
const char* const kSquareVertices = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";

// A binary PLY of the unit square (two triangles), values written in the given byte order.
std::string binary_square(bool big_endian, std::uint8_t second_list_length = 3,
                          std::int32_t last_index = 3) {
  std::string out = std::string("ply\nformat ") +
                    (big_endian ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 4\nproperty double x\nproperty float y\n"
                    "property short z\nelement face 2\nproperty list uchar int vertex_indices\n"
                    "end_header\n";
  const auto put = [&](const void* value, size_t bytes) {
    std::string raw(static_cast<const char*>(value), bytes);  // this host is little endian
    if (big_endian) raw.assign(raw.rbegin(), raw.rend());
    out += raw;
  };
  const double xs[] = {0, 1, 1, 0};
  const float ys[] = {0, 0, 1, 1};
  for (int v = 0; v < 4; ++v) {
    const std::int16_t z = 0;
    put(&xs[v], 8);
    put(&ys[v], 4);
    put(&z, 2);
  }
  const std::int32_t faces[2][3] = {{0, 1, 2}, {0, 2, last_index}};
  for (int f = 0; f < 2; ++f) {
    const std::uint8_t n = f == 0 ? 3 : second_list_length;
    put(&n, 1);
    for (int k = 0; k < 3; ++k) put(&faces[f][k], 4);
  }
  return out;
}

TEST(ReadPly, AsciiAndBothBinaryOrdersReadTheSameSquare) {
  const std::string ascii =
      std::string(kAsciiSquareHeader) + kSquareVertices + "3 0 1 2\n3 0 2 3\n";
  expect_same_surface(from_bytes(ascii), square());
  expect_same_surface(from_bytes(binary_square(false)), square());
  expect_same_surface(from_bytes(binary_square(true)), square());
  // Bytes that start like PLY are PLY whatever the hint; "" and a file work the same.
  expect_same_surface(from_bytes(binary_square(false), "obj"), square());
  expect_same_surface(from_bytes(binary_square(false), ""), square());
  TempDir dir;
  expect_same_surface(load_mesh(dir.write("square.bin", binary_square(true))), square());
}

TEST(ReadPly, KeepsFileOrderAndFullPrecision) {
  TempDir dir;
  TriMesh m = test::grid(3, 2, 0.137);
  m.vertices(4, 2) = 0.1 + 1e-12;  // beyond float precision
  const std::string path = dir.file("grid.ply");
  save_mesh(m, path);
  const TriMesh loaded = load_mesh(path);
  EXPECT_EQ(loaded.vertices, m.vertices);
  EXPECT_EQ(loaded.faces, m.faces);
}

// Found by fuzz_mesh (fuzz/corpus/mesh/regress_ply_face_index_past_2_32): assimp's PLY reader
// wrapped a 74-digit face index to about 2^32 and asked for 32 GiB.
TEST(ReadPly, FaceIndicesAreCheckedBeforeAnythingFollowsThem) {
  const std::string head = std::string(kAsciiSquareHeader) + kSquareVertices + "3 0 1 2\n";
  expect_error(head + "3 0 " + std::string(74, '9') + " 2\n",
               {"malformed PLY body, line 15 ('face' element 1)", "vertex index '9999",
                "is not an integer"});
  expect_error(head + "3 0 4294967297 2\n", {"corner 1 is vertex 4294967297, out of range [0, 4)"});
  expect_error(head + "3 0 -1 2\n", {"corner 1 is vertex -1, out of range"});
  expect_error(head + "3 0 4 2\n", {"corner 1 is vertex 4, out of range [0, 4)"});
  expect_error(binary_square(false, 3, 4), {"malformed PLY body, byte", "('face' element 1)",
                                            "corner 2 is vertex 4, out of range [0, 4)"});
  expect_error(binary_square(true, 3, -7), {"corner 2 is vertex -7"});
  // A list longer than the bytes left is refused before it is read.
  expect_error(binary_square(false, 250), {"list 'vertex_indices' of 250 values runs past"});
  expect_error(head + "200 0 1 2\n", {"list 'vertex_indices' declares 200 values"});
  expect_error(head + "-3 0 1 2\n", {"length of list 'vertex_indices' is not a non-negative"});
}

TEST(ReadPly, ShortOrMalformedBodiesAreErrors) {
  expect_error(std::string(kAsciiSquareHeader) + kSquareVertices + "3 0 1 2\n3 0 2",
               {"the file ends in 'face' element 1 of 2"});
  expect_error(std::string(kAsciiSquareHeader) + "0 0 0\n1 0 zero\n",
               {"line 11 ('vertex' element 1)", "'zero' is not a number"});
  const std::string binary = binary_square(false);
  expect_error(binary.substr(0, binary.size() - 2),
               {"('face' element 1): list 'vertex_indices' of 3 values runs past the end"});
  const size_t body = binary.find("end_header\n") + 11;
  expect_error(binary.substr(0, body + 20), {"the file ends in 'vertex' element 1 of 4"});
  expect_error(std::string(kAsciiSquareHeader) + "1e999x 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n",
               {"'1e999x' is not a number"});
  // Numbers beyond double's range load as infinities, which validation names.
  expect_error(
      std::string(kAsciiSquareHeader) + "1e999 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
      {"non-finite"});
}

TEST(ReadPly, HeadersTheReaderCannotUseAreErrors) {
  const std::string tail = "element face 0\nproperty list uchar int vertex_indices\nend_header\n";
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n" +
                   tail + "0 0\n",
               {"the vertex element has no property 'z'"});
  expect_error("ply\nformat ascii 1.0\n" + tail, {"no 'vertex' element"});
  expect_error("ply\nformat ascii 1.0\nelement vertex 0\nelement vertex 0\n" + tail,
               {"line 4: a second 'vertex' element"});
  expect_error(
      "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float x\n" + tail,
      {"line 5: a second property 'x'"});
  expect_error("ply\nformat ascii 1.0\nelement vertex 0\nproperty list float int x\n" + tail,
               {"line 4: a list's length type must be an integer type"});
  expect_error(
      "ply\nformat ascii 1.0\nelement vertex 0\nelement face 0\n"
      "property list uchar float vertex_indices\nend_header\n",
      {"the face property 'vertex_indices' must be a list of integers"});
  expect_error(
      "ply\nformat ascii 1.0\nelement vertex 0\nelement tristrips 1\n"
      "property list int int vertex_indices\nend_header\n1 0\n",
      {"'tristrips' elements are not read"});
  // A .ply file that is not PLY says so.
  TempDir dir;
  const std::string path = dir.write("text.ply", "solid nothing\n");
  expect_mesh_error([&] { load_mesh(path); }, path, {"not a PLY file"});
}

TEST(ReadPly, OtherElementsAndPropertiesAreSkipped) {
  // Colours, normals, a list of texture coordinates, an element of no properties (whatever its
  // count: nothing is read for it) and an unknown element: skipped, and the square loads.
  const std::string ply =
      "ply\nformat ascii 1.0\nelement nothing 999999999999999999\nelement vertex 4\n"
      "property float nx\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement face 2\nproperty list uchar float texcoord\n"
      "property list uchar uint vertex_index\nproperty int flags\nelement material 1\n"
      "property float shininess\nend_header\n"
      "0 0 0 0 255\n0 1 0 0 255\n0 1 1 0 255\n0 0 1 0 255\n"
      "2 0.5 0.5 3 0 1 2 7\n0 3 0 2 3 7\n0.25\n";
  expect_same_surface(from_bytes(ply), square());
}

TEST(ReadPly, QuadsSplitInsideEvenWhenConcave) {
  // A dart: its corner 3 lies inside the triangle of the other three, so the diagonal 0-2
  // would put a triangle outside the quad; 1-3 is the one inside.
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n2 1 0\n0 2 0\n0.5 1 0\n4 0 1 2 3\n";
  const TriMesh m = from_bytes(ply);
  ASSERT_EQ(m.num_faces(), 2);
  double area = 0.0;
  for (int f = 0; f < 2; ++f) {
    const Vec3 a = m.vertices.row(m.faces(f, 0)), b = m.vertices.row(m.faces(f, 1)),
               c = m.vertices.row(m.faces(f, 2));
    const double z = (b - a).cross(c - a).z();
    EXPECT_GT(z, 0.0) << "triangle " << f << " is flipped";
    area += 0.5 * z;
  }
  EXPECT_NEAR(area, 1.5, 1e-6);  // the dart's area
  // A pentagon: a fan of three triangles.
  const std::string pentagon =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n1.5 1 0\n0.5 1.5 0\n-0.5 1 0\n5 0 1 2 3 4\n";
  EXPECT_EQ(from_bytes(pentagon).num_faces(), 3);
}

}  // namespace
}  // namespace hood_cloth
