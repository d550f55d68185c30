// Garment graphs, batched feature arrays, body-edge restriction and normalisers.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "../common/grid_mesh.h"
#include "hood_cloth/model/graph_inputs.h"
#include "hood_cloth/physics/jacobi_step.h"

namespace hood_cloth {
namespace {

NetworkConfig small_config() {
  NetworkConfig c;
  c.schedule = "f,c0|d:c0,c1|c1|u:f,c0";
  return c;
}

// A garment state with a body below it: the grid at z = 0.01 over a body grid at z = 0.
struct Scene {
  TriMesh cloth = testing::grid_mesh(7, 7, 0.02, 0.01);
  GarmentGraph graph = GarmentGraph::build(cloth, {0, 6}, 2, "grid");
  Points x_curr, x_prev, targets;
  Eigen::VectorXd mass;
  TriMesh body = testing::grid_mesh(5, 5, 0.03, 0.0);
  Points body_prev, body_next, body_normals;
  PointGrid grid;

  Scene() {
    x_curr = cloth.vertices;
    x_prev = x_curr;
    for (int v = 0; v < x_prev.rows(); ++v) x_prev(v, 2) -= 0.001 * v;  // distinct velocities
    targets = x_curr;
    targets.row(6) += Eigen::RowVector3d(0.0, 0.0, 0.005);
    mass = Eigen::VectorXd::LinSpaced(x_curr.rows(), 1e-3, 2e-3);
    body_prev = body.vertices;
    body_prev.col(0).array() -= 0.002;
    body_next = body.vertices;
    body_next.col(2).array() += 0.001;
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
    in.dt = 1.0 / 30.0;
    in.body_prev = &body_prev;
    in.body_curr = &body.vertices;
    in.body_next = &body_next;
    in.body_normals = &body_normals;
    in.body_grid = &grid;
    return in;
  }
};

TEST(GarmentGraph, HoldsLevelsNodeTypesAndRestEdges) {
  Scene s;
  const GarmentGraph& g = s.graph;
  EXPECT_EQ(g.num_vertices(), 49);
  EXPECT_EQ(g.hierarchy.num_levels(), 3);
  EXPECT_EQ(g.node_type[0], kNodePinned);
  EXPECT_EQ(g.node_type[6], kNodePinned);
  EXPECT_EQ(g.node_type[3], kNodeNormal);
  // Every fine vertex is on a mesh edge; coarse levels hold fewer nodes, nested.
  const auto count = [](const std::vector<std::uint8_t>& m) {
    return std::accumulate(m.begin(), m.end(), 0);
  };
  EXPECT_EQ(count(g.on_level[0]), 49);
  EXPECT_LT(count(g.on_level[1]), 49);
  EXPECT_LT(count(g.on_level[2]), count(g.on_level[1]));
  for (int v = 0; v < 49; ++v) {
    if (g.on_level[2][v]) {
      EXPECT_TRUE(g.on_level[1][v]);
    }
  }
  // Rest features: vector and norm of each directed edge.
  const EdgeSet& f = g.hierarchy.levels[0];
  for (int k = 0; k < f.size(); ++k) {
    const Vec3 d = (g.rest.row(f.senders[k]) - g.rest.row(f.receivers[k])).transpose();
    EXPECT_NEAR(g.rest_edge[0][4 * k + 0], d.x(), 1e-7);
    EXPECT_NEAR(g.rest_edge[0][4 * k + 3], d.norm(), 1e-7);
  }
  EXPECT_THROW(GarmentGraph::build(s.cloth, {49}, 2, "grid"), ModelError);
}

TEST(GraphBuilder, FeatureShapesAndValues) {
  Scene s;
  GraphBuilder builder(small_config());
  GraphBatch b;
  builder.begin(&b);
  GarmentStepInput in = s.input();
  in.material.mu = 30000;
  builder.add(in, &b);
  builder.finish(&b);

  const int n = 49;
  EXPECT_EQ(b.num_garments(), 1);
  EXPECT_EQ(b.num_cloth, n);
  const int nbody = b.num_nodes - b.num_cloth;
  EXPECT_GT(nbody, 0);
  EXPECT_EQ(static_cast<int>(b.node_features.size()), b.num_nodes * kNodeContinuousFeatures);
  EXPECT_EQ(static_cast<int>(b.node_type.size()), b.num_nodes);
  EXPECT_EQ(static_cast<int>(b.x_curr.size()), 3 * n);
  for (int l = 0; l < 3; ++l) {
    EXPECT_EQ(b.levels[l].size(), s.graph.hierarchy.levels[l].size()) << l;
    EXPECT_EQ(static_cast<int>(b.levels[l].features.size()), b.levels[l].size() * kEdgeFeatures);
  }
  // Every cloth vertex is within 3 cm of the body grid (1 cm above it, spacing 3 cm).
  EXPECT_EQ(b.num_body_pairs(), n);
  EXPECT_EQ(static_cast<int>(b.body.features.size()), 2 * n * kBodyEdgeFeatures);

  const std::array<float, 3> mat = material_features(in.material, NetworkConfig().material_range);
  for (int v = 0; v < n; ++v) {
    const float* f = &b.node_features[v * kNodeContinuousFeatures];
    const bool pinned = v == 0 || v == 6;
    const Vec3 vel = pinned ? Vec3((s.targets.row(v) - s.x_curr.row(v)).transpose())
                            : Vec3((s.x_curr.row(v) - s.x_prev.row(v)).transpose());
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f[k], vel[k], 1e-7) << v;
    EXPECT_NEAR(std::sqrt(f[3] * f[3] + f[4] * f[4] + f[5] * f[5]), 1.0, 1e-6);
    EXPECT_FLOAT_EQ(f[6], 1.0f / 30.0f);
    EXPECT_NEAR(f[7], std::log(s.mass[v]), 1e-6);
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(f[8 + k], mat[k]);
    EXPECT_EQ(b.node_type[v], pinned ? kNodePinned : kNodeNormal);
    EXPECT_EQ(b.pinned[v], pinned ? 1 : 0);
  }
  for (int j = b.num_cloth; j < b.num_nodes; ++j) {
    const float* f = &b.node_features[j * kNodeContinuousFeatures];
    const int bv = b.body_vertex[j - b.num_cloth];
    EXPECT_NEAR(f[0], s.body.vertices(bv, 0) - s.body_prev(bv, 0), 1e-7);
    EXPECT_NEAR(f[5], 1.0, 1e-6);  // flat body: normal +z
    EXPECT_FLOAT_EQ(f[7], -1.0f);
    EXPECT_FLOAT_EQ(f[10], -1.0f);
    EXPECT_EQ(b.node_type[j], kNodeBody);
    EXPECT_EQ(b.node_level[j], 0);
  }
  // Mesh-edge features: x_src - x_dst with the pinned vertex 6 at its target.
  Points xf = s.x_curr;
  xf.row(6) = s.targets.row(6);
  const EdgeArrays& e = b.levels[0];
  for (int k = 0; k < e.size(); ++k) {
    const Vec3 d = (xf.row(e.senders[k]) - xf.row(e.receivers[k])).transpose();
    const float* f = &e.features[k * kEdgeFeatures];
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(f[c], d[c], 1e-7);
    EXPECT_NEAR(f[3], d.norm(), 1e-7);
    EXPECT_FLOAT_EQ(f[8], 1.0f / 30.0f);
    EXPECT_FLOAT_EQ(f[10], mat[1]);
  }
  // Body edges: forward = cloth - body, reverse negates the vectors only.
  const int pairs = b.num_body_pairs();
  for (int p = 0; p < pairs; ++p) {
    const int c = static_cast<int>(b.body.senders[p]);
    const int bn = static_cast<int>(b.body.receivers[p]);
    EXPECT_LT(c, b.num_cloth);
    EXPECT_GE(bn, b.num_cloth);
    EXPECT_EQ(b.body.senders[pairs + p], bn);
    EXPECT_EQ(b.body.receivers[pairs + p], c);
    const int bv = b.body_vertex[bn - b.num_cloth];
    const Vec3 d = (xf.row(c) - s.body.vertices.row(bv)).transpose();
    const Vec3 dn = (xf.row(c) - s.body_next.row(bv)).transpose();
    EXPECT_LE(d.norm(), 0.03 + 1e-12);
    const float* f = &b.body.features[p * kBodyEdgeFeatures];
    const float* r = &b.body.features[(pairs + p) * kBodyEdgeFeatures];
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(f[k], d[k], 1e-7);
      EXPECT_NEAR(f[4 + k], dn[k], 1e-7);
      EXPECT_FLOAT_EQ(r[k], -f[k]);
      EXPECT_FLOAT_EQ(r[4 + k], -f[4 + k]);
    }
    EXPECT_FLOAT_EQ(r[3], f[3]);
    EXPECT_FLOAT_EQ(r[7], f[7]);
    EXPECT_FLOAT_EQ(r[8], f[8]);
  }
}

TEST(GraphBuilder, JacobiStepFeatureSitsBeforeTheMaterialValues) {
  Scene s;
  NetworkConfig config = small_config();
  config.jacobi_step_feature = true;
  config.feature_thickness = 6e-4;
  config.feature_gravity = 9.7;
  GraphBuilder builder(config);
  GraphBatch b, plain;
  GarmentStepInput in = s.input();
  in.material.mu = 30000;
  in.material.bending = 2e-4;
  builder.begin(&b);
  builder.add(in, &b);
  builder.finish(&b);
  GraphBuilder plain_builder(small_config());
  plain_builder.begin(&plain);
  plain_builder.add(in, &plain);
  plain_builder.finish(&plain);

  const int w = kNodeContinuousFeatures + kJacobiStepFeatures;
  ASSERT_EQ(config.node_continuous_features(), w);
  ASSERT_EQ(b.node_width, w);
  ASSERT_EQ(plain.node_width, kNodeContinuousFeatures);
  ASSERT_EQ(b.node_features.size(), static_cast<size_t>(b.num_nodes) * w);
  // The step at the inertial guess, pinned vertices at their targets.
  Points inertial = 2.0 * s.x_curr - s.x_prev;
  inertial.row(0) = s.targets.row(0);
  inertial.row(6) = s.targets.row(6);
  Points step;
  jacobi_step(*s.graph.geometry, s.graph.jacobi_coefficients, in.material, s.mass, 6e-4, 9.7, in.dt,
              inertial, &step);
  bool moved = false;
  for (int r = 0; r < b.num_nodes; ++r) {
    const float* f = &b.node_features[static_cast<size_t>(r) * w];
    const float* p = &plain.node_features[static_cast<size_t>(r) * kNodeContinuousFeatures];
    // The other columns are the plain batch's, the material values moved 3 to the right.
    for (int c = 0; c < kNodeNormalizedFeatures; ++c) ASSERT_EQ(f[c], p[c]) << r;
    for (int c = kNodeNormalizedFeatures; c < kNodeContinuousFeatures; ++c) {
      ASSERT_EQ(f[c + kJacobiStepFeatures], p[c]) << r;
    }
    const bool zero = r >= b.num_cloth || r == 0 || r == 6;  // body and pinned nodes
    for (int k = 0; k < 3; ++k) {
      const float expected = zero ? 0.0f : static_cast<float>(step(r, k));
      ASSERT_EQ(f[kNodeNormalizedFeatures + k], expected) << r << " " << k;
    }
    moved = moved || (!zero && step.row(r).norm() > 1e-6);
  }
  EXPECT_TRUE(moved);

  // The normalisers cover the step; a plain network's do not fit this batch.
  Normalizers norm = Normalizers::for_config(config);
  EXPECT_EQ(norm.node.size(), kNodeNormalizedFeatures + kJacobiStepFeatures);
  accumulate_batch(b, &norm);
  normalize_batch(norm, &b);
  Normalizers plain_norm = Normalizers::for_config(small_config());
  EXPECT_THROW(accumulate_batch(plain, &norm), ModelError);
  EXPECT_THROW(normalize_batch(plain_norm, &b), ModelError);
}

TEST(GraphBuilder, BatchesGarmentsWithOffsetIndices) {
  Scene s;
  GraphBuilder builder(small_config());
  GraphBatch one, two;
  builder.begin(&one);
  builder.add(s.input(), &one);
  builder.finish(&one);
  builder.begin(&two);
  builder.add(s.input(), &two);
  GarmentStepInput no_body = s.input();
  no_body.body_curr = no_body.body_next = no_body.body_prev = no_body.body_normals = nullptr;
  no_body.body_grid = nullptr;
  builder.add(no_body, &two);
  builder.add(s.input(), &two);
  builder.finish(&two);

  const int n = one.num_cloth, nb = one.num_nodes - one.num_cloth;
  EXPECT_EQ(two.num_garments(), 3);
  EXPECT_EQ(two.cloth_offset, (std::vector<int>{0, n, 2 * n, 3 * n}));
  EXPECT_EQ(two.num_cloth, 3 * n);
  EXPECT_EQ(two.num_nodes, 3 * n + 2 * nb);
  EXPECT_EQ(two.body_offset, (std::vector<int>{3 * n, 3 * n + nb, 3 * n + nb, 3 * n + 2 * nb}));
  EXPECT_EQ(two.levels[1].size(), 3 * one.levels[1].size());
  const int e1 = one.levels[1].size();
  for (int k = 0; k < e1; ++k) {
    EXPECT_EQ(two.levels[1].senders[k + 2 * e1], one.levels[1].senders[k] + 2 * n);
  }
  EXPECT_EQ(two.num_body_pairs(), 2 * one.num_body_pairs());
  const int p1 = one.num_body_pairs();
  for (int p = 0; p < p1; ++p) {
    // Third garment: cloth offset 2n, body nodes after the first garment's.
    EXPECT_EQ(two.body.senders[p1 + p], one.body.senders[p] + 2 * n);
    EXPECT_EQ(two.body.receivers[p1 + p], one.body.receivers[p] + 2 * n + nb);
  }
  // Cloth node features of the third garment equal the first's.
  for (int i = 0; i < n * kNodeContinuousFeatures; ++i) {
    ASSERT_EQ(two.node_features[2 * n * kNodeContinuousFeatures + i], one.node_features[i]);
  }
}

TEST(GraphBuilder, BodyPairsAreRestrictedToTheNodesOfLevels) {
  Scene s;
  GraphBuilder builder(small_config());
  GraphBatch b;
  builder.begin(&b);
  builder.add(s.input(), &b);
  builder.finish(&b);
  std::vector<std::int64_t> all, c1, c0c1;
  body_pairs_on_levels(b, {}, &all);
  body_pairs_on_levels(b, {2}, &c1);
  body_pairs_on_levels(b, {1, 2}, &c0c1);
  EXPECT_EQ(static_cast<int>(all.size()), b.num_body_pairs());
  EXPECT_LT(c1.size(), c0c1.size());
  EXPECT_LT(c0c1.size(), all.size());
  for (std::int64_t p : c1) EXPECT_TRUE(s.graph.on_level[2][b.body.senders[p]]);
}

TEST(GraphBuilder, RejectsMismatchedInputs) {
  Scene s;
  GraphBuilder builder(small_config());
  GraphBatch b;
  builder.begin(&b);
  GarmentStepInput in = s.input();
  Points wrong(3, 3);
  in.x_prev = &wrong;
  EXPECT_THROW(builder.add(in, &b), ModelError);
  in = s.input();
  in.dt = 0;
  EXPECT_THROW(builder.add(in, &b), ModelError);
  in = s.input();
  const GarmentGraph shallow = GarmentGraph::build(s.cloth, {}, 1, "shallow");
  in.graph = &shallow;
  EXPECT_THROW(builder.add(in, &b), ModelError);
}

TEST(Normalizers, StandardiseWithAccumulatedStatisticsThenFreeze) {
  Scene s;
  const NetworkConfig config = small_config();
  GraphBuilder builder(config);
  GraphBatch b;
  builder.begin(&b);
  builder.add(s.input(), &b);
  builder.finish(&b);
  Normalizers norm = Normalizers::for_config(config);
  accumulate_batch(b, &norm);
  const GraphBatch raw = b;
  normalize_batch(norm, &b);

  // Normalised columns have mean 0 and std 1 over the batch (or are constant and map to 0).
  const auto check = [](const std::vector<float>& data, int rows, int width, int normalized) {
    for (int c = 0; c < normalized; ++c) {
      double sum = 0, sq = 0;
      for (int r = 0; r < rows; ++r) {
        sum += data[r * width + c];
        sq += data[r * width + c] * data[r * width + c];
      }
      const double mean = sum / rows, var = sq / rows - mean * mean;
      EXPECT_NEAR(mean, 0.0, 1e-4) << c;
      EXPECT_TRUE(std::abs(var - 1.0) < 1e-3 || var < 1e-12) << c << " var " << var;
    }
  };
  check(b.node_features, b.num_nodes, kNodeContinuousFeatures, kNodeNormalizedFeatures);
  check(b.levels[0].features, b.levels[0].size(), kEdgeFeatures, kEdgeNormalizedFeatures);
  check(b.body.features, b.body.size(), kBodyEdgeFeatures, kBodyEdgeFeatures);
  // Material columns are left alone.
  for (int r = 0; r < b.num_nodes; ++r) {
    for (int c = kNodeNormalizedFeatures; c < kNodeContinuousFeatures; ++c) {
      ASSERT_EQ(b.node_features[r * kNodeContinuousFeatures + c],
                raw.node_features[r * kNodeContinuousFeatures + c]);
    }
  }
  norm.freeze();
  EXPECT_TRUE(norm.frozen());
  EXPECT_THROW(accumulate_batch(raw, &norm), ModelError);

  const FeatureNormalizer& n = norm.node;
  const FeatureNormalizer copy =
      FeatureNormalizer::from_sums(n.size(), n.count(), n.sum(), n.sum_squares(), true);
  EXPECT_EQ(copy.mean(), n.mean());
  EXPECT_EQ(copy.stddev(), n.stddev());
  EXPECT_THROW(FeatureNormalizer::from_sums(3, 1, {0, 0}, {0, 0, 0}, false), ModelError);
  // Before any data: identity.
  FeatureNormalizer empty(2);
  float row[2] = {3.0f, -1.0f};
  empty.normalize(row, 1, 2);
  EXPECT_EQ(row[0], 3.0f);
  EXPECT_EQ(row[1], -1.0f);
}

}  // namespace
}  // namespace hood_cloth
