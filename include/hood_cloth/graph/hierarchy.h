// HOOD's hierarchy of coarsened garment graphs (Grigorev et al., CVPR 2023; docs/hood-method.md
// section 2): BFS-parity coarsening from the graph centre, applied recursively.
//
// Level convention: level 0 is the fine graph (the mesh edges, HOOD's "f"); level l >= 1 is the
// l-th coarse level (HOOD's "c{l-1}"). HierarchyOptions::num_coarse_levels counts the coarse
// levels only; HOOD's default of 2 gives 3 levels: f, c0, c1.
//
// One coarsening step, on the graph G of level l with BFS distance d from the centre of each
// connected component (the rules of the reference implementation, utils/coarse.py):
//  1. The coarse nodes are the nodes with even d.
//  2. For each odd node, each neighbour at d - 1 is joined to each neighbour at d + 1.
//  3. For each odd node with no neighbour at d + 1, its neighbours at d - 1 are joined pairwise
//     when they are more than 2 hops apart in the graph of rule 2.
//  4. For each even node v in ascending order, and each even neighbour a of v in G in ascending
//     order, (a, v) is kept when a and v are more than 2 hops apart in the coarse graph built so
//     far (rules 2 and 3 and the rule-4 edges already kept).
// The next level coarsens the result the same way. Every coarse edge joins nodes at most 2
// hops apart in G, and each component's coarse graph stays connected.
//
// Centres: one per connected component (the reference crashes on disconnected meshes), computed
// once on the fine graph and reused at every level, as the reference does: the centre has d = 0,
// so it is a node of every level, and its eccentricity halves from one level to the next.
#pragma once

#include <vector>

#include "hood_cloth/graph/adjacency.h"

namespace hood_cloth {

/// How graph centres are computed.
struct CenterOptions {
  /// Components with at most this many vertices always get an exact centre.
  int exact_max_vertices = 8192;
  /// Larger components stop after this many BFS sweeps (>= 1) if the exact centre is not
  /// certified by then, and take the vertex with the smallest eccentricity upper bound.
  int max_bfs_large = 256;
};

/// The centre of one connected component.
struct GraphCenter {
  int component = -1;    ///< component id (see connected_components())
  int vertex = -1;       ///< the centre vertex
  int eccentricity = 0;  ///< its eccentricity in hops: exact when `exact`, else an upper bound
  bool exact = false;    ///< whether `vertex` is certified to have minimal eccentricity
  int num_bfs = 0;       ///< BFS sweeps spent
};

/// A centre (vertex of minimal eccentricity) of every connected component of `graph`, given its
/// labelling (`component`, `num_components` from connected_components()), indexed by component.
///
/// Exact all-pairs BFS costs O(V E). Instead this bounds every vertex's eccentricity from the
/// BFS sweeps done so far (Takes and Kosters, "Computing the eccentricity distribution of large
/// graphs", 2013): a sweep from w gives max(d(v,w), ecc(w) - d(v,w)) <= ecc(v) <= ecc(w) +
/// d(v,w). Sweeps alternate between the vertex with the largest upper bound (peripheral, the
/// first two form a double sweep) and the candidate with the smallest lower bound. It stops when
/// no unresolved vertex can have an eccentricity below the best one known, which certifies a
/// centre; on mesh-like graphs that takes a handful of sweeps, on cycle-like graphs up to V.
/// Components over options.exact_max_vertices are capped at options.max_bfs_large sweeps (then
/// `exact` is false). Which centre is returned among ties is deterministic but unspecified.
/// Throws GraphError when the labelling does not match the graph or the options are invalid.
std::vector<GraphCenter> find_centers(const Adjacency& graph, const std::vector<int>& component,
                                      int num_components, const CenterOptions& options = {});

/// Exact eccentricity of `vertex` in its component (one BFS), in hops.
int eccentricity(const Adjacency& graph, int vertex);

/// One coarsening step (rules 1-4 above) of `graph`, given each vertex's BFS distance from its
/// component's centre (`distance`, size num_vertices(); -1 marks vertices not in this level,
/// which are skipped). Returns the coarse graph over the same vertex indices: vertices outside
/// the coarse level have no neighbours. Deterministic. Throws GraphError on a size mismatch or on
/// a `distance` that is not a BFS distance (adjacent vertices more than 1 apart).
Adjacency coarsen(const Adjacency& graph, const std::vector<int>& distance);

/// Options of build_hierarchy().
struct HierarchyOptions {
  /// Number of coarse levels (>= 0); HOOD uses 2 (levels f, c0, c1).
  int num_coarse_levels = 2;
  CenterOptions center;
  /// Optional centres to use instead of computing them: exactly one vertex per connected
  /// component, in any order (e.g. another centre among ties, as the reference samples one).
  std::vector<int> centers;
};

/// The hierarchy of a garment graph.
struct GraphHierarchy {
  /// Directed edges of every level, both directions (layout: see EdgeSet); levels[0] is the
  /// fine graph, levels[l] the l-th coarse level; size num_coarse_levels + 1.
  std::vector<EdgeSet> levels;
  /// Sorted vertices of every level: level_nodes[0] is every vertex, level_nodes[l] the even
  /// vertices of level l - 1, so each level's nodes are a subset of the level below.
  std::vector<std::vector<int>> level_nodes;
  /// Per vertex, the deepest level with an edge at the vertex (0 .. num_coarse_levels), HOOD's
  /// "vertex_level" feature. A vertex on no edge at all is 0.
  std::vector<int> vertex_level;
  /// Connected component of every vertex of the fine graph, and their count.
  std::vector<int> component;
  int num_components = 0;
  /// The centre used for each component.
  std::vector<GraphCenter> centers;

  /// Number of levels, fine included (num_coarse_levels + 1).
  int num_levels() const { return static_cast<int>(levels.size()); }
};

/// Builds the hierarchy of `fine` (the garment's mesh-edge graph). Throws GraphError on invalid
/// options or given centres (not one per component, out of range).
GraphHierarchy build_hierarchy(const Adjacency& fine, const HierarchyOptions& options = {});

/// Builds the hierarchy of a mesh's edge graph (see build_hierarchy(const Adjacency&, ...)).
GraphHierarchy build_hierarchy(const MeshTopology& topology, const HierarchyOptions& options = {});

}  // namespace hood_cloth
