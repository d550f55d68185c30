// Flat square-cell grid meshes, the small garments and body patches of many tests and of the
// benchmarks.
#pragma once

#include "hood_cloth/core/types.h"
#include "hood_cloth/mesh/topology.h"

namespace hood_cloth::testing {

/// The triangles of an nx x ny vertex grid whose vertex (i, j) is j * nx + i: two per cell,
/// counter-clockwise seen from +z when x grows with i and y with j. Cell (i, j) is split along
/// its (i, j)-(i+1, j+1) diagonal where `along_main(i, j)` is true, else along the other one;
/// `along_main` is called once per cell, row by row (j outer), so a random one is reproducible.
template <class AlongMain>
Triangles grid_faces(int nx, int ny, AlongMain along_main) {
  Triangles faces(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      if (along_main(i, j)) {
        faces.row(f++) << a, b, d;
        faces.row(f++) << a, d, c;
      } else {
        faces.row(f++) << a, b, c;
        faces.row(f++) << b, d, c;
      }
    }
  }
  return faces;
}

/// grid_faces with every cell split along its main diagonal.
inline Triangles grid_faces(int nx, int ny) {
  return grid_faces(nx, ny, [](int, int) { return true; });
}

/// grid_faces with the diagonals alternating like a chequerboard (no preferred direction).
inline Triangles alternating_grid_faces(int nx, int ny) {
  return grid_faces(nx, ny, [](int i, int j) { return (i + j) % 2 == 0; });
}

/// nx x ny vertices of spacing h (m) in the plane z = z0, from (x0, y0) along +x and +y: vertex
/// j * nx + i at (x0 + i h, y0 + j h), the numbering of grid_faces.
inline Points grid_vertices(int nx, int ny, double h, double z0 = 0.0, double x0 = 0.0,
                            double y0 = 0.0) {
  Points v(nx * ny, 3);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) v.row(j * nx + i) << x0 + i * h, y0 + j * h, z0;
  }
  return v;
}

/// grid_vertices(nx, ny, h, z0, x0, y0) with cells split as grid_faces(nx, ny).
inline TriMesh grid_mesh(int nx, int ny, double h, double z0 = 0.0, double x0 = 0.0,
                         double y0 = 0.0) {
  TriMesh m;
  m.vertices = grid_vertices(nx, ny, h, z0, x0, y0);
  m.faces = grid_faces(nx, ny);
  return m;
}

}  // namespace hood_cloth::testing
