// A small garment over a body patch, as network input, for the train tests.
#pragma once

#include "../common/grid_mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/model/graph_inputs.h"

namespace hood_cloth::testing {

/// A 9 x 9 garment 1 cm above a body patch that covers half of it, moving; vertex 0 pinned.
struct SmallScene {
  TriMesh cloth = grid_mesh(9, 9, 0.02, 0.012);
  GarmentGraph graph;
  Points x_curr, x_prev, targets;
  Eigen::VectorXd mass;
  TriMesh body = grid_mesh(4, 7, 0.03, 0.0);
  Points body_prev, body_next, body_normals;
  PointGrid grid;

  explicit SmallScene(int coarse_levels = 2)
      : graph(GarmentGraph::build(cloth, {0}, coarse_levels, "small")) {
    x_curr = cloth.vertices;
    x_prev = x_curr;
    for (int v = 0; v < x_prev.rows(); ++v) {
      x_prev(v, 2) += 0.0004 * (v % 5);
      x_prev(v, 0) -= 0.0002 * (v % 3);
    }
    targets = x_curr;
    targets.row(0) += Eigen::RowVector3d(0.001, 0.0, 0.002);
    mass = lumped_masses(cloth.vertices, cloth.faces, 0.2);
    body_prev = body.vertices;
    body_prev.col(2).array() -= 0.001;
    body_next = body.vertices;
    body_next.col(0).array() += 0.002;
    body_normals = vertex_normals(body.vertices, body.faces);
    grid = PointGrid(body.vertices, 0.03);
  }
  GarmentStepInput input() const {
    GarmentStepInput in;
    in.graph = &graph;
    in.x_prev = &x_prev;
    in.x_curr = &x_curr;
    in.pin_targets = &targets;
    in.mass = &mass;
    in.body_prev = &body_prev;
    in.body_curr = &body.vertices;
    in.body_next = &body_next;
    in.body_normals = &body_normals;
    in.body_grid = &grid;
    return in;
  }
};

}  // namespace hood_cloth::testing
