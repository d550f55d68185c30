// Graph adjacency, centres and the HOOD coarsening hierarchy: hand-checked small graphs and
// invariants on random meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "../common/grid_mesh.h"
#include "hood_cloth/graph/hierarchy.h"
#include "hood_cloth/mesh/topology.h"

namespace hood_cloth {
namespace {

std::vector<Edge> path_edges(int n) {
  std::vector<Edge> e;
  for (int i = 0; i + 1 < n; ++i) e.push_back({i, i + 1});
  return e;
}

std::vector<Edge> cycle_edges(int n) {
  std::vector<Edge> e = path_edges(n);
  e.push_back({n - 1, 0});
  return e;
}

// 4-connected w x h grid graph, vertex x + w * y.
std::vector<Edge> grid_edges(int w, int h) {
  std::vector<Edge> e;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (x + 1 < w) e.push_back({x + w * y, x + 1 + w * y});
      if (y + 1 < h) e.push_back({x + w * y, x + w * (y + 1)});
    }
  }
  return e;
}

// Triangulated w x h vertex grid with spacing 1 cm, diagonals chosen by `rng` (or all the same
// way without one).
TriMesh grid_mesh(int w, int h, std::mt19937* rng = nullptr) {
  TriMesh m;
  m.vertices = testing::grid_vertices(w, h, 0.01);
  m.faces =
      testing::grid_faces(w, h, [&](int, int) { return rng == nullptr || (*rng)() % 2 == 0; });
  return m;
}

// Every vertex's exact eccentricity (all-pairs BFS).
std::vector<int> all_eccentricities(const Adjacency& g) {
  std::vector<int> ecc(g.num_vertices());
  for (int v = 0; v < g.num_vertices(); ++v) ecc[v] = eccentricity(g, v);
  return ecc;
}

std::vector<Edge> level_edges(const GraphHierarchy& h, int level) {
  const EdgeSet& s = h.levels[level];
  std::vector<Edge> e;
  for (int k = 0; k < s.num_undirected(); ++k) e.push_back({s.senders[k], s.receivers[k]});
  return e;
}

// Hop distance between a and b in g (-1 when unreachable).
int hops(const Adjacency& g, int a, int b) {
  std::vector<int> d;
  bfs_distances(g, {a}, &d);
  return d[b];
}

TEST(Adjacency, FromEdgesMergesDuplicatesAndSorts) {
  const Adjacency g = adjacency_from_edges(4, {{2, 0}, {0, 2}, {1, 0}, {3, 2}, {0, 1}});
  EXPECT_EQ(g.num_vertices(), 4);
  EXPECT_EQ(g.num_edges(), 3);
  EXPECT_EQ(std::vector<int>(g.begin(0), g.end(0)), (std::vector<int>{1, 2}));
  EXPECT_EQ(std::vector<int>(g.begin(2), g.end(2)), (std::vector<int>{0, 3}));
  EXPECT_EQ(undirected_edges(g), (std::vector<Edge>{{0, 1}, {0, 2}, {2, 3}}));
  const EdgeSet s = bidirectional_edges(g);
  EXPECT_EQ(s.senders, (std::vector<int>{0, 0, 2, 1, 2, 3}));
  EXPECT_EQ(s.receivers, (std::vector<int>{1, 2, 3, 0, 0, 2}));
  EXPECT_EQ(s.num_undirected(), 3);
  EXPECT_THROW(adjacency_from_edges(3, {{0, 3}}), GraphError);
  EXPECT_THROW(adjacency_from_edges(3, {{-1, 1}}), GraphError);
  EXPECT_THROW(adjacency_from_edges(3, {{1, 1}}), GraphError);
  EXPECT_EQ(adjacency_from_edges(0, {}).num_vertices(), 0);
}

TEST(Adjacency, MeshEdgesAndTopologyAgree) {
  const TriMesh m = grid_mesh(4, 3);
  const MeshTopology t = build_topology(m);
  const EdgeSet mesh = mesh_edges(t);
  const EdgeSet from_graph = bidirectional_edges(adjacency_from_topology(t));
  EXPECT_EQ(mesh.senders, from_graph.senders);
  EXPECT_EQ(mesh.receivers, from_graph.receivers);
  // 4 x 3 vertices: 3 * 3 horizontal + 4 * 2 vertical + 3 * 2 diagonal edges.
  EXPECT_EQ(mesh.num_undirected(), 9 + 8 + 6);
  EXPECT_EQ(mesh.size(), 2 * 23);
}

TEST(Adjacency, ComponentsAndBfs) {
  const Adjacency g = adjacency_from_edges(7, {{0, 1}, {1, 2}, {4, 5}});
  std::vector<int> comp;
  EXPECT_EQ(connected_components(g, &comp), 4);
  EXPECT_EQ(comp, (std::vector<int>{0, 0, 0, 1, 2, 2, 3}));
  std::vector<int> d;
  bfs_distances(g, {0, 5}, &d);
  EXPECT_EQ(d, (std::vector<int>{0, 1, 2, -1, 1, 0, -1}));
  EXPECT_THROW(bfs_distances(g, {7}, &d), GraphError);
}

TEST(Centers, PathCycleGrid) {
  for (int n : {1, 2, 3, 8, 9}) {
    const Adjacency g = adjacency_from_edges(n, path_edges(n));
    const std::vector<int> comp(n, 0);
    const GraphCenter c = find_centers(g, comp, 1)[0];
    EXPECT_TRUE(c.exact);
    EXPECT_EQ(c.eccentricity, n / 2) << n;
    // Odd paths have one centre, even paths two.
    EXPECT_TRUE(c.vertex == n / 2 || c.vertex == (n - 1) / 2) << n;
  }
  const GraphCenter ring =
      find_centers(adjacency_from_edges(10, cycle_edges(10)), std::vector<int>(10, 0), 1)[0];
  EXPECT_TRUE(ring.exact);
  EXPECT_EQ(ring.eccentricity, 5);
  const GraphCenter grid =
      find_centers(adjacency_from_edges(25, grid_edges(5, 5)), std::vector<int>(25, 0), 1)[0];
  EXPECT_EQ(grid.vertex, 12);
  EXPECT_EQ(grid.eccentricity, 4);
}

TEST(Centers, MatchAllPairsBfsOnRandomMeshes) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 12; ++trial) {
    const int w = 3 + static_cast<int>(rng() % 14), h = 2 + static_cast<int>(rng() % 14);
    const Adjacency g = adjacency_from_topology(build_topology(grid_mesh(w, h, &rng)));
    std::vector<int> comp;
    const int nc = connected_components(g, &comp);
    ASSERT_EQ(nc, 1);
    const GraphCenter c = find_centers(g, comp, nc)[0];
    const std::vector<int> ecc = all_eccentricities(g);
    EXPECT_TRUE(c.exact);
    EXPECT_EQ(c.eccentricity, *std::min_element(ecc.begin(), ecc.end())) << w << "x" << h;
    EXPECT_EQ(ecc[c.vertex], c.eccentricity);
    EXPECT_LE(c.num_bfs, g.num_vertices());
  }
}

TEST(Centers, CappedSearchReportsAnUpperBound) {
  // A tube: every vertex of the middle ring is a centre, so certifying one takes many sweeps.
  const int w = 40, h = 9;
  std::vector<Edge> e;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = x + w * y, r = (x + 1) % w + w * y;
      e.push_back({i, r});
      if (y + 1 < h) e.push_back({i, i + w});
    }
  }
  const Adjacency g = adjacency_from_edges(w * h, e);
  const std::vector<int> comp(w * h, 0);
  CenterOptions capped;
  capped.exact_max_vertices = 0;
  capped.max_bfs_large = 3;
  const GraphCenter c = find_centers(g, comp, 1, capped)[0];
  EXPECT_FALSE(c.exact);
  EXPECT_EQ(c.num_bfs, 3);
  EXPECT_GE(c.eccentricity, eccentricity(g, c.vertex));
  const GraphCenter exact = find_centers(g, comp, 1)[0];
  EXPECT_TRUE(exact.exact);
  EXPECT_EQ(exact.eccentricity, 4 + 20);  // half the length plus half the circumference
  EXPECT_GE(c.eccentricity, exact.eccentricity);
  CenterOptions bad;
  bad.max_bfs_large = 0;
  EXPECT_THROW(find_centers(g, comp, 1, bad), GraphError);
  EXPECT_THROW(find_centers(g, std::vector<int>(3, 0), 1), GraphError);
  EXPECT_THROW(find_centers(g, std::vector<int>(w * h, 1), 1), GraphError);
}

TEST(Hierarchy, PathByHand) {
  HierarchyOptions o;
  o.num_coarse_levels = 3;
  const GraphHierarchy h = build_hierarchy(adjacency_from_edges(9, path_edges(9)), o);
  ASSERT_EQ(h.num_levels(), 4);
  EXPECT_EQ(h.centers[0].vertex, 4);
  EXPECT_EQ(level_edges(h, 0), path_edges(9));
  EXPECT_EQ(level_edges(h, 1), (std::vector<Edge>{{0, 2}, {2, 4}, {4, 6}, {6, 8}}));
  EXPECT_EQ(level_edges(h, 2), (std::vector<Edge>{{0, 4}, {4, 8}}));
  EXPECT_TRUE(level_edges(h, 3).empty());
  EXPECT_EQ(h.level_nodes[1], (std::vector<int>{0, 2, 4, 6, 8}));
  EXPECT_EQ(h.level_nodes[2], (std::vector<int>{0, 4, 8}));
  EXPECT_EQ(h.level_nodes[3], (std::vector<int>{4}));
  EXPECT_EQ(h.vertex_level, (std::vector<int>{2, 0, 1, 0, 2, 0, 1, 0, 2}));
  // Reverse halves of each edge set.
  const EdgeSet& s = h.levels[1];
  EXPECT_EQ(s.senders, (std::vector<int>{0, 2, 4, 6, 2, 4, 6, 8}));
  EXPECT_EQ(s.receivers, (std::vector<int>{2, 4, 6, 8, 0, 2, 4, 6}));
}

TEST(Hierarchy, CycleByHand) {
  HierarchyOptions o;
  o.num_coarse_levels = 3;
  o.centers = {0};
  const GraphHierarchy h8 = build_hierarchy(adjacency_from_edges(8, cycle_edges(8)), o);
  EXPECT_EQ(level_edges(h8, 1), (std::vector<Edge>{{0, 2}, {0, 6}, {2, 4}, {4, 6}}));
  EXPECT_EQ(level_edges(h8, 2), (std::vector<Edge>{{0, 4}}));
  EXPECT_TRUE(level_edges(h8, 3).empty());
  EXPECT_EQ(h8.level_nodes[3], (std::vector<int>{0}));
  // Six vertices: vertex 3 (d = 3) has no outer neighbour, but its inner neighbours 2 and 4 are
  // 2 hops apart through the centre already, so rule 3 adds nothing and the ring opens.
  const GraphHierarchy h6 = build_hierarchy(adjacency_from_edges(6, cycle_edges(6)), o);
  EXPECT_EQ(level_edges(h6, 1), (std::vector<Edge>{{0, 2}, {0, 4}}));
  // With a computed centre the result is the same up to rotation.
  const GraphHierarchy free8 = build_hierarchy(adjacency_from_edges(8, cycle_edges(8)));
  const int c = free8.centers[0].vertex;
  std::vector<Edge> rotated;
  for (const Edge& e : level_edges(h8, 1)) {
    const int a = (e[0] + c) % 8, b = (e[1] + c) % 8;
    rotated.push_back({std::min(a, b), std::max(a, b)});
  }
  std::sort(rotated.begin(), rotated.end());
  EXPECT_EQ(level_edges(free8, 1), rotated);
}

TEST(Hierarchy, RulesThreeAndFourByHand) {
  HierarchyOptions o;
  o.centers = {0};
  // Ten-cycle: vertex 5 (d = 5) has no outer neighbour and its inner neighbours 4 and 6 are 4
  // hops apart in the rule-2 graph (4-2-0-8-6), so rule 3 joins them: the ring stays closed.
  const GraphHierarchy c10 = build_hierarchy(adjacency_from_edges(10, cycle_edges(10)), o);
  EXPECT_EQ(level_edges(c10, 1), (std::vector<Edge>{{0, 2}, {0, 8}, {2, 4}, {4, 6}, {6, 8}}));
  EXPECT_EQ(level_edges(c10, 2), (std::vector<Edge>{{0, 4}, {0, 6}}));
  // Nine-cycle: 4 and 5 are adjacent at d = 4 and 4 hops apart in the coarse graph, so rule 4
  // keeps their edge. One level down they are 2 hops apart through the centre: dropped.
  const GraphHierarchy c9 = build_hierarchy(adjacency_from_edges(9, cycle_edges(9)), o);
  EXPECT_EQ(level_edges(c9, 1), (std::vector<Edge>{{0, 2}, {0, 7}, {2, 4}, {4, 5}, {5, 7}}));
  EXPECT_EQ(level_edges(c9, 2), (std::vector<Edge>{{0, 4}, {0, 5}}));
  // Three arms 0-1-2-3-4, 0-5-6-7-8, 0-9-10-11-12 whose ends form a triangle at d = 4. Rule 4
  // is incremental: after keeping 4-8 and 4-12, 8 and 12 are 2 hops apart, so 8-12 is dropped.
  const std::vector<Edge> arms = {{0, 1},   {1, 2},   {2, 3}, {3, 4},  {0, 5},
                                  {5, 6},   {6, 7},   {7, 8}, {0, 9},  {9, 10},
                                  {10, 11}, {11, 12}, {4, 8}, {8, 12}, {4, 12}};
  const GraphHierarchy a = build_hierarchy(adjacency_from_edges(13, arms), o);
  EXPECT_EQ(
      level_edges(a, 1),
      (std::vector<Edge>{{0, 2}, {0, 6}, {0, 10}, {2, 4}, {4, 8}, {4, 12}, {6, 8}, {10, 12}}));
  EXPECT_EQ(level_edges(a, 2), (std::vector<Edge>{{0, 4}, {0, 8}, {0, 12}}));
}

TEST(Hierarchy, FiveByFiveGridByHand) {
  // Vertex x + 5 y; centre 12 = (2, 2); d is the Manhattan distance to it.
  const GraphHierarchy h = build_hierarchy(adjacency_from_edges(25, grid_edges(5, 5)));
  EXPECT_EQ(h.centers[0].vertex, 12);
  // Rule 2 through the d = 1 ring joins the centre to the d = 2 ring (diagonals and straight
  // 2-hop links); through the d = 3 ring it joins each corner to its three d = 2 neighbours.
  // Adjacent vertices always have opposite parity here, so rules 3 and 4 add nothing.
  const std::vector<Edge> level1 = {{0, 2},   {0, 6},   {0, 10},  {2, 4},   {2, 12},
                                    {4, 8},   {4, 14},  {6, 12},  {8, 12},  {10, 12},
                                    {10, 20}, {12, 14}, {12, 16}, {12, 18}, {12, 22},
                                    {14, 24}, {16, 20}, {18, 24}, {20, 22}, {22, 24}};
  EXPECT_EQ(level_edges(h, 1), level1);
  EXPECT_EQ(level_edges(h, 2), (std::vector<Edge>{{0, 12}, {4, 12}, {12, 20}, {12, 24}}));
  EXPECT_EQ(h.level_nodes[1], (std::vector<int>{0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24}));
  EXPECT_EQ(h.level_nodes[2], (std::vector<int>{0, 4, 12, 20, 24}));
  for (int v = 0; v < 25; ++v) {
    const int expected = (v == 0 || v == 4 || v == 12 || v == 20 || v == 24) ? 2
                         : v % 2 == 0                                        ? 1
                                                                             : 0;
    EXPECT_EQ(h.vertex_level[v], expected) << v;
  }
}

TEST(Hierarchy, TwoComponentMeshByHand) {
  // Component A: a 3 x 3 vertex grid mesh (vertices 0-8, diagonals (i, i+4)); component B: a
  // quad of two triangles (vertices 9-12). The reference implementation crashes here.
  TriMesh m = grid_mesh(3, 3);
  m.vertices.conservativeResize(13, 3);
  m.vertices.bottomRows(4) << 1, 0, 0, 1.01, 0, 0, 1.01, 0.01, 0, 1, 0.01, 0;
  m.faces.conservativeResize(10, 3);
  m.faces.bottomRows(2) << 9, 10, 11, 9, 11, 12;
  const MeshTopology t = build_topology(m);
  HierarchyOptions o;
  o.centers = {9, 4};
  const GraphHierarchy h = build_hierarchy(t, o);
  EXPECT_EQ(h.num_components, 2);
  EXPECT_EQ(h.centers[0].vertex, 4);
  EXPECT_EQ(h.centers[1].vertex, 9);
  // From 4, the odd ring is {0, 1, 3, 5, 7, 8} and d = 2 is {2, 6}: 1 and 5 join 4 to 2, 3 and
  // 7 join 4 to 6. In B everything but 9 is odd with no outer neighbour and one inner one.
  EXPECT_EQ(level_edges(h, 1), (std::vector<Edge>{{2, 4}, {4, 6}}));
  EXPECT_TRUE(level_edges(h, 2).empty());
  EXPECT_EQ(h.level_nodes[1], (std::vector<int>{2, 4, 6, 9}));
  EXPECT_EQ(h.level_nodes[2], (std::vector<int>{4, 9}));
  EXPECT_EQ(h.vertex_level, (std::vector<int>{0, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0, 0, 0}));

  // Computed centres: one per component, each of minimal eccentricity (A's centres are 0, 4
  // and 8 under this triangulation's hop metric, B's are 9 and 11).
  const GraphHierarchy free = build_hierarchy(t);
  ASSERT_EQ(free.centers.size(), 2u);
  EXPECT_EQ(free.centers[0].eccentricity, 2);
  EXPECT_TRUE(free.centers[0].vertex == 0 || free.centers[0].vertex == 4 ||
              free.centers[0].vertex == 8);
  EXPECT_EQ(free.centers[1].eccentricity, 1);
  EXPECT_TRUE(free.centers[1].vertex == 9 || free.centers[1].vertex == 11);

  o.centers = {4};
  EXPECT_THROW(build_hierarchy(t, o), GraphError);
  o.centers = {4, 8};
  EXPECT_THROW(build_hierarchy(t, o), GraphError);
  o.centers = {4, 13};
  EXPECT_THROW(build_hierarchy(t, o), GraphError);
  o.centers.clear();
  o.num_coarse_levels = -1;
  EXPECT_THROW(build_hierarchy(t, o), GraphError);
  o.num_coarse_levels = 0;
  EXPECT_EQ(build_hierarchy(t, o).num_levels(), 1);
}

TEST(Hierarchy, CoarsenRejectsNonBfsDistances) {
  const Adjacency g = adjacency_from_edges(3, path_edges(3));
  EXPECT_THROW(coarsen(g, {0, 1}), GraphError);
  EXPECT_THROW(coarsen(g, {0, 2, 1}), GraphError);
  EXPECT_THROW(coarsen(g, {0, -1, 1}), GraphError);
  EXPECT_EQ(undirected_edges(coarsen(g, {1, 0, 1})), std::vector<Edge>{});
  EXPECT_EQ(undirected_edges(coarsen(g, {0, 1, 2})), (std::vector<Edge>{{0, 2}}));
}

// Invariants of a hierarchy of `fine` (see the header), checked exhaustively.
void check_invariants(const Adjacency& fine, const GraphHierarchy& h) {
  const int n = fine.num_vertices();
  ASSERT_EQ(static_cast<int>(h.vertex_level.size()), n);
  std::vector<int> ecc = all_eccentricities(fine);
  std::vector<int> comp;
  ASSERT_EQ(connected_components(fine, &comp), h.num_components);
  for (const GraphCenter& c : h.centers) {
    EXPECT_EQ(comp[c.vertex], c.component);
    int radius = n;
    for (int v = 0; v < n; ++v) {
      if (comp[v] == c.component) radius = std::min(radius, ecc[v]);
    }
    EXPECT_EQ(ecc[c.vertex], radius);
    EXPECT_EQ(c.eccentricity, radius);
  }
  Adjacency below = fine;
  std::vector<int> level_of(n, 0);
  for (int l = 0; l < h.num_levels(); ++l) {
    const EdgeSet& s = h.levels[l];
    const int e = s.num_undirected();
    ASSERT_EQ(s.size(), 2 * e);
    std::vector<Edge> edges;
    for (int k = 0; k < e; ++k) {
      // First half strictly ascending (unique, u < v), second half the reverses.
      EXPECT_LT(s.senders[k], s.receivers[k]);
      if (k > 0) {
        EXPECT_LT(std::make_pair(s.senders[k - 1], s.receivers[k - 1]),
                  std::make_pair(s.senders[k], s.receivers[k]));
      }
      EXPECT_EQ(s.senders[k + e], s.receivers[k]);
      EXPECT_EQ(s.receivers[k + e], s.senders[k]);
      edges.push_back({s.senders[k], s.receivers[k]});
    }
    const Adjacency g = adjacency_from_edges(n, edges);
    const std::vector<int>& nodes = h.level_nodes[l];
    std::vector<char> in_level(n, 0);
    for (const int v : nodes) in_level[v] = 1;
    if (l > 0) {
      // Nodes are a subset of the level below; edges join level nodes at most 2 hops apart
      // below.
      EXPECT_TRUE(std::includes(h.level_nodes[l - 1].begin(), h.level_nodes[l - 1].end(),
                                nodes.begin(), nodes.end()));
      // Strictly fewer while the level below has an edge (a centre's neighbours are odd).
      if (h.levels[l - 1].size() > 0) {
        EXPECT_LT(nodes.size(), h.level_nodes[l - 1].size());
      } else {
        EXPECT_EQ(nodes.size(), h.level_nodes[l - 1].size());
      }
      for (const Edge& ed : edges) {
        EXPECT_TRUE(in_level[ed[0]] && in_level[ed[1]]);
        const int d = hops(below, ed[0], ed[1]);
        EXPECT_TRUE(d == 1 || d == 2) << "level " << l << " edge " << ed[0] << "-" << ed[1];
        level_of[ed[0]] = level_of[ed[1]] = l;
      }
    }
    // Each component's level nodes are connected within the level, through its centre.
    std::vector<int> centres;
    for (const GraphCenter& c : h.centers) {
      EXPECT_TRUE(in_level[c.vertex]);
      centres.push_back(c.vertex);
    }
    std::vector<int> d;
    bfs_distances(g, centres, &d);
    for (const int v : nodes) EXPECT_GE(d[v], 0) << "level " << l << " vertex " << v;
    below = g;
  }
  EXPECT_EQ(h.vertex_level, level_of);
}

TEST(Hierarchy, InvariantsOnRandomMeshes) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 8; ++trial) {
    const int w = 4 + static_cast<int>(rng() % 20), h = 3 + static_cast<int>(rng() % 20);
    TriMesh m = grid_mesh(w, h, &rng);
    // Drop random triangles (holes, several components, isolated vertices) and relabel the
    // vertices at random so no result depends on the grid's numbering.
    std::vector<int> keep;
    for (int f = 0; f < m.num_faces(); ++f) {
      if (rng() % 10 != 0) keep.push_back(f);
    }
    Triangles faces(static_cast<int>(keep.size()), 3);
    std::vector<int> perm(m.num_vertices());
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    for (std::size_t k = 0; k < keep.size(); ++k) {
      for (int j = 0; j < 3; ++j) faces(static_cast<int>(k), j) = perm[m.faces(keep[k], j)];
    }
    m.faces = faces;
    const MeshTopology t = build_topology(m);
    HierarchyOptions o;
    o.num_coarse_levels = 3;
    const GraphHierarchy hier = build_hierarchy(t, o);
    SCOPED_TRACE(::testing::Message() << w << "x" << h << " components " << hier.num_components);
    check_invariants(adjacency_from_topology(t), hier);
  }
}

TEST(Hierarchy, LevelsShrinkOnALargeGrid) {
  std::mt19937 rng(31);
  const MeshTopology t = build_topology(grid_mesh(60, 50, &rng));
  const GraphHierarchy h = build_hierarchy(t, {});
  ASSERT_EQ(h.num_levels(), 3);
  EXPECT_EQ(h.num_components, 1);
  EXPECT_TRUE(h.centers[0].exact);
  for (int l = 1; l < h.num_levels(); ++l) {
    // Every other BFS ring is kept: about half the nodes. Edges fall by a factor too (less than
    // 2 at deeper levels, where rule 2 joins all inner to all outer neighbours).
    const double node_ratio =
        static_cast<double>(h.level_nodes[l].size()) / h.level_nodes[l - 1].size();
    const double edge_ratio = static_cast<double>(h.levels[l].size()) / h.levels[l - 1].size();
    EXPECT_GT(node_ratio, 0.4) << l;
    EXPECT_LT(node_ratio, 0.6) << l;
    EXPECT_LT(edge_ratio, 0.9) << l;
  }
  EXPECT_LT(h.levels[1].size(), 0.6 * h.levels[0].size());
}

}  // namespace
}  // namespace hood_cloth
