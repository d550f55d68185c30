// Undirected graphs over garment vertices: CSR adjacency, directed edge sets for the network
// (every undirected edge stored in both directions), components and BFS distances.
#pragma once

#include <array>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

struct MeshTopology;

/// Thrown on a malformed graph input (vertex out of range, self loop, bad option).
class GraphError : public Error {
 public:
  using Error::Error;
};

/// An undirected edge (u, v) between vertex indices.
using Edge = std::array<int, 2>;

/// Undirected simple graph in CSR form: the neighbours of v are
/// neighbors[offsets[v] .. offsets[v + 1]), sorted ascending, without duplicates or self loops,
/// and u lists v exactly when v lists u.
struct Adjacency {
  std::vector<int> offsets{0};  ///< size num_vertices() + 1
  std::vector<int> neighbors;   ///< size 2 * num_edges()

  /// Number of vertices.
  int num_vertices() const { return static_cast<int>(offsets.size()) - 1; }
  /// Number of undirected edges.
  int num_edges() const { return static_cast<int>(neighbors.size()) / 2; }
  /// Number of neighbours of vertex v (unchecked index).
  int degree(int v) const { return offsets[v + 1] - offsets[v]; }
  /// First and one-past-last neighbour of vertex v (unchecked index).
  const int* begin(int v) const { return neighbors.data() + offsets[v]; }
  const int* end(int v) const { return neighbors.data() + offsets[v + 1]; }
};

/// Builds the adjacency of `num_vertices` vertices from undirected `edges`, in any orientation;
/// duplicates (either orientation) are merged. Throws GraphError on a vertex out of
/// [0, num_vertices) or a self loop.
Adjacency adjacency_from_edges(int num_vertices, const std::vector<Edge>& edges);

/// The vertex adjacency of a mesh's topology (its CSR adjacency, unchanged).
Adjacency adjacency_from_topology(const MeshTopology& topology);

/// The undirected edges (u < v) of `graph`, sorted lexicographically.
std::vector<Edge> undirected_edges(const Adjacency& graph);

/// A directed edge set for message passing: edge k goes from senders[k] to receivers[k].
/// Built from E undirected edges, it holds 2E entries: entries [0, E) are the edges (u, v) with
/// u < v in lexicographic order, entries [E, 2E) the same edges reversed in the same order, so
/// the reverse of entry k is entry (k + E) mod 2E.
struct EdgeSet {
  std::vector<int> senders;
  std::vector<int> receivers;

  /// Number of directed entries (2E).
  int size() const { return static_cast<int>(senders.size()); }
  /// Number of undirected edges (E).
  int num_undirected() const { return size() / 2; }
};

/// Every edge of `graph` in both directions (layout: see EdgeSet).
EdgeSet bidirectional_edges(const Adjacency& graph);

/// The garment's mesh edges: the unique undirected edges of `topology` in both directions
/// (layout: see EdgeSet).
EdgeSet mesh_edges(const MeshTopology& topology);

/// Labels the connected components of `graph`: (*component)[v] in [0, count), numbered in the
/// order of their lowest vertex; an isolated vertex is a component of its own. Returns count.
int connected_components(const Adjacency& graph, std::vector<int>* component);

/// Hop distances from the nearest of `sources` (multi-source BFS) into `distance` (resized to
/// num_vertices(); -1 where unreachable). Throws GraphError on a source out of range.
void bfs_distances(const Adjacency& graph, const std::vector<int>& sources,
                   std::vector<int>* distance);

}  // namespace hood_cloth
