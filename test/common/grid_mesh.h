// A flat square-cell grid mesh, the small garment and body patch of many tests.
#pragma once

#include "hood_cloth/core/types.h"
#include "hood_cloth/mesh/topology.h"

namespace hood_cloth::testing {

/// nx x ny vertices of spacing h (m) in the plane z = z0, from (x0, y0) along +x and +y (vertex
/// j * nx + i at (x0 + i h, y0 + j h)), two triangles per cell counter-clockwise seen from +z.
inline TriMesh grid_mesh(int nx, int ny, double h, double z0 = 0.0, double x0 = 0.0,
                         double y0 = 0.0) {
  TriMesh m;
  m.vertices.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) m.vertices.row(j * nx + i) << x0 + i * h, y0 + j * h, z0;
  }
  m.faces.resize(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      m.faces.row(f++) << a, b, d;
      m.faces.row(f++) << a, d, c;
    }
  }
  return m;
}

}  // namespace hood_cloth::testing
