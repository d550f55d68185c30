// The immutable per-garment data the energies need: rest geometry, masses, hinges, pins.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/physics/material.h"

namespace hood_cloth {

/// Precomputed rest state of one garment (immutable during a run).
struct ClothModel {
  Points rest;      ///< N x 3 rest positions, m
  Triangles faces;  ///< F x 3
  MeshTopology topology;
  Material material;
  Eigen::VectorXd rest_area;  ///< F, m^2
  /// F, inverse of the 2D rest edge matrix Dm = [X1 - X0, X2 - X0] expressed in an orthonormal
  /// basis (u, v) of the rest triangle's plane, u along X1 - X0.
  std::vector<Eigen::Matrix2d> dm_inverse;
  Eigen::VectorXd mass;     ///< N, kg (lumped, rho * A / 3)
  std::vector<int> pinned;  ///< sorted vertex indices whose positions are prescribed

  /// One bending hinge per interior edge, as (x0, x1, x2, x3): the edge x0-x1, x2 the opposite
  /// vertex of the face wound (x0, x1, x2), x3 the opposite vertex of the face wound (x1, x0, x3).
  std::vector<std::array<int, 4>> hinges;
  /// Per hinge, k_bend / (4 (A0 + A1)) with A0, A1 the rest areas of its faces (J/m^2): the
  /// bending energy of the hinge is hinge_weight * l^2 * theta^2 / 2.
  Eigen::VectorXd hinge_weight;

  /// Builds the model from a validated rest mesh (see validate_mesh: manifold, consistently
  /// oriented, no unreferenced vertices). `name` is used in error messages. Throws PhysicsError
  /// on an invalid material, empty or non-finite mesh, degenerate rest triangles, a vertex on no
  /// triangle, inconsistently oriented neighbouring triangles or pinned indices out of range;
  /// MeshError from build_topology on non-manifold edges.
  static ClothModel build(const TriMesh& rest_mesh, const Material& material,
                          std::vector<int> pinned = {}, const std::string& name = "garment");
  int num_vertices() const { return static_cast<int>(rest.rows()); }
  int num_faces() const { return static_cast<int>(faces.rows()); }
  /// Whether vertex `v` is pinned (binary search in `pinned`).
  bool is_pinned(int v) const;
};

}  // namespace hood_cloth
