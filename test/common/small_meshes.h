// The smallest closed and open meshes, shared by tests and the fuzz seed writer.
#pragma once

#include "hood_cloth/core/types.h"

namespace hood_cloth::testing {

/// The unit right tetrahedron (vertices at the origin and on the three axes, m), closed and
/// oriented outwards.
inline TriMesh tetrahedron() {
  TriMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.faces.resize(4, 3);
  m.faces << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return m;
}

}  // namespace hood_cloth::testing
