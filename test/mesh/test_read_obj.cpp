// The OBJ reader behind load_mesh() (src/mesh/read_obj.cpp), through the public loaders.
#include <gtest/gtest.h>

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

TriMesh from_bytes(const std::string& bytes, const std::string& hint = "obj") {
  return test::load_bytes(bytes, hint);
}

void expect_error(const std::string& bytes, const std::vector<std::string>& parts) {
  test::expect_bytes_error(bytes, "obj", parts);
}

const char* const kSquareVertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

TEST(ReadObj, EveryCornerFormAndStatementReadsTheSameSquare) {
  expect_same_surface(from_bytes(std::string(kSquareVertices) + "f 1 2 3\nf 1 3 4\n"), square());
  // A quad; vt and vn fields; groups, materials, smoothing, comments, blank lines and CRLF.
  expect_same_surface(
      from_bytes("# exported\r\nmtllib square.mtl\r\no square\r\n" + std::string(kSquareVertices) +
                 "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n\ng all\nusemtl cloth\n"
                 "s off\nf 1/1/1 2/2/1 3/3/1 4//1  # the quad\n"),
      square());
  // Negative indices count back from the last vertex so far; a positive one may look ahead.
  expect_same_surface(from_bytes("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nf 1 3 4\nv 0 1 0\n"),
                      square());
  // w divides the position; colours after x y z are ignored; '+' signs; a continued line.
  expect_same_surface(from_bytes("v 0 0 0 2\nv +2 0 0 2\nv 1 1 0 1 0.5 0.5\nv 0 1 0 1 0 0 1\n"
                                 "f 1 2 \\\n 3\nf 1/1 3/3 4/4\n"),
                      square());
  // Points, lines and faces of fewer than three corners are dropped with their vertices.
  expect_same_surface(
      from_bytes(std::string(kSquareVertices) + "v 5 5 5\np 5\nl 1 5\nf 1 5\nf 1 2 3\nf 1 3 4\n"),
      square());
  // With no hint the content tells; a file's extension works as the hint does.
  expect_same_surface(
      from_bytes("# comment\n\n" + std::string(kSquareVertices) + "f 1 2 3 4\n", ""), square());
  TempDir dir;
  expect_same_surface(
      load_mesh(dir.write("square.OBJ", std::string(kSquareVertices) + "f 1 2 3 4\n")), square());
  expect_same_surface(
      load_mesh(dir.write("square.txt", std::string(kSquareVertices) + "f 1 2 3 4\n")), square());
}

TEST(ReadObj, KeepsFileOrderAndFullPrecision) {
  TempDir dir;
  TriMesh m = test::grid(3, 2, 0.137);
  m.vertices(4, 2) = 0.1 + 1e-12;  // beyond float precision
  // Vertex order other than the order the faces first use them: the file's order is kept.
  m.vertices.row(0).swap(m.vertices.row(11));
  for (int f = 0; f < m.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& v = m.faces(f, k);
      v = v == 0 ? 11 : v == 11 ? 0 : v;
    }
  }
  const std::string path = dir.file("grid.obj");
  save_mesh(m, path);
  const TriMesh loaded = load_mesh(path);
  EXPECT_EQ(loaded.vertices, m.vertices);
  EXPECT_EQ(loaded.faces, m.faces);
}

TEST(ReadObj, MalformedStatementsAreErrorsNamingTheLine) {
  const std::string v = kSquareVertices;
  expect_error(v + "f 1 2 3\nf 1 3 5\n", {"malformed OBJ, line 6", "vertex index 5 is out of range",
                                          "the file has 4 vertices"});
  expect_error(v + "f 1 2 0\n", {"line 5", "corner '0': OBJ indices start at 1"});
  expect_error(v + "f -5 2 3\n", {"line 5", "corner '-5' counts back past the first vertex (4"});
  expect_error(v + "f 1 2 " + std::string(30, '9') + "\n",
               {"line 5", "does not start with a vertex index"});
  expect_error(v + "f 1 2 x\n", {"line 5", "corner 'x' does not start with a vertex index"});
  expect_error(v + "f 1 2 3/a\n", {"corner '3/a': 'a' is not an index"});
  expect_error(v + "f 1 2 3/1/1/1\n", {"corner '3/1/1/1' has more than three fields"});
  expect_error("v 0 0\n", {"line 1", "'v' takes 3 numbers", "got 2"});
  expect_error("v 0 0 0 1 2\n", {"got 5"});
  expect_error("v 0 0 1e999x\n", {"line 1", "'1e999x' is not a number"});
  expect_error("v 0 0 0 0\n", {"line 1", "the vertex weight w is 0"});
  expect_error("v 0 0 0\nv 0\\\n 0 0\nv 0 z 0\n", {"line 4", "'z' is not a number"});
  expect_error(v + "f 1 2 3\n" + std::string(1, '\0'),
               {"not an OBJ text file (a NUL byte at offset 40)"});
  expect_error(v + "vt 0 0\n", {"no triangles in the file"});
  // Numbers beyond double's range load as infinities, which validation names.
  expect_error("v 1e999 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", {"non-finite"});
}

// Found by fuzz_mesh (fuzz/corpus/mesh/regress_obj_assimp_segv): this malformed OBJ made assimp
// 5.2's OBJ importer write through a bad pointer (a SEGV). The project's reader refuses its NUL
// bytes; with no hint its first statement ('f', after a comment) makes it OBJ too, so assimp
// never sees it.
TEST(ReadObj, TheInputThatCrashedAssimpIsAnError) {
  const std::string file = test::fuzz_mesh_input("regress_obj_assimp_segv");
  expect_error(file, {"not an OBJ text file (a NUL byte at offset 8)"});
  expect_mesh_error([&] { from_bytes(file, ""); }, "mem", {"a NUL byte at offset 8"});
}

}  // namespace
}  // namespace hood_cloth
