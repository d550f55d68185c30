// The immutable per-garment data the energies need: rest geometry, masses, hinges, pins.
#pragma once

#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/physics/material.h"

namespace hood_cloth {

/// Precomputed rest state of one garment (immutable during a run).
struct ClothModel {
  Points rest;                 ///< N x 3 rest positions, m
  Triangles faces;             ///< F x 3
  MeshTopology topology;
  Material material;
  Eigen::VectorXd rest_area;   ///< F, m^2
  std::vector<Eigen::Matrix2d> dm_inverse;  ///< F, inverse of the 2D rest edge matrix Dm
  Eigen::VectorXd mass;        ///< N, kg (lumped, rho * A / 3)
  std::vector<int> pinned;     ///< sorted vertex indices whose positions are prescribed

  /// Builds the model from a validated rest mesh. Throws Error on degenerate rest triangles or
  /// pinned indices out of range.
  static ClothModel build(const TriMesh& rest_mesh, const Material& material,
                          std::vector<int> pinned = {});
  int num_vertices() const { return static_cast<int>(rest.rows()); }
};

}  // namespace hood_cloth
