#include "hood_cloth/graph/hierarchy.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <limits>

#include "hood_cloth/mesh/topology.h"

namespace hood_cloth {
namespace {

constexpr int kUnbounded = std::numeric_limits<int>::max();

// BFS from `source` over its component; fills `distance` for the vertices it reaches (which it
// lists in `visited`, in BFS order) and returns the largest distance. `distance` must be -1 on
// entry for the whole component; the caller resets it through `visited`.
int bfs_component(const Adjacency& g, int source, std::vector<int>& distance,
                  std::vector<int>& visited) {
  visited.clear();
  distance[source] = 0;
  visited.push_back(source);
  for (std::size_t head = 0; head < visited.size(); ++head) {
    const int u = visited[head];
    for (const int* it = g.begin(u); it != g.end(u); ++it) {
      if (distance[*it] < 0) {
        distance[*it] = distance[u] + 1;
        visited.push_back(*it);
      }
    }
  }
  return distance[visited.back()];
}

// Whether b is within 2 hops of a, for any neighbour-list type (CSR or vector of vectors).
template <typename NeighboursOf>
bool within_two_hops(const NeighboursOf& neighbours_of, int a, int b) {
  if (a == b) return true;
  for (const int m : neighbours_of(a)) {
    if (m == b) return true;
    for (const int m2 : neighbours_of(m)) {
      if (m2 == b) return true;
    }
  }
  return false;
}

// A range over one vertex's CSR neighbours, for range-for.
struct NeighbourRange {
  const int* first;
  const int* last;
  const int* begin() const { return first; }
  const int* end() const { return last; }
};

// Centre of one component (its vertices `nodes`, ascending) by eccentricity bounds; see
// find_centers() in the header. `lower`, `upper`, `distance` and `visited` are scratch arrays of
// the graph's size (distance all -1 on entry and on return).
GraphCenter component_center(const Adjacency& g, const std::vector<int>& nodes,
                             const CenterOptions& options, std::vector<int>& lower,
                             std::vector<int>& upper, std::vector<int>& distance,
                             std::vector<int>& visited) {
  GraphCenter center;
  if (nodes.size() == 1) {
    center.vertex = nodes[0];
    center.exact = true;
    return center;
  }
  for (const int v : nodes) {
    lower[v] = 0;
    upper[v] = kUnbounded;
  }
  const int budget = static_cast<int>(nodes.size()) <= options.exact_max_vertices
                         ? kUnbounded
                         : options.max_bfs_large;
  auto resolved = [&](int v) { return lower[v] == upper[v]; };
  int radius_bound = kUnbounded;  // min over vertices of the upper bounds
  for (;;) {
    // Pick the next sweep source: first the lowest vertex, then alternately the unresolved vertex
    // with the largest upper bound (peripheral: tightens the candidates' lower bounds) and the
    // candidate with the smallest lower bound (central: may certify the radius).
    int w = -1;
    if (center.num_bfs == 0) {
      w = nodes[0];
    } else if (center.num_bfs % 2 == 1) {
      for (const int v : nodes) {
        if (!resolved(v) && (w < 0 || upper[v] > upper[w])) w = v;
      }
    }
    if (w < 0) {
      for (const int v : nodes) {
        if (!resolved(v) && lower[v] < radius_bound &&
            (w < 0 || lower[v] < lower[w] || (lower[v] == lower[w] && upper[v] > upper[w]))) {
          w = v;
        }
      }
    }
    const int ecc = bfs_component(g, w, distance, visited);
    ++center.num_bfs;
    radius_bound = kUnbounded;
    for (const int v : visited) {
      const int d = distance[v];
      lower[v] = std::max({lower[v], d, ecc - d});
      upper[v] = std::min(upper[v], ecc + d);
      radius_bound = std::min(radius_bound, upper[v]);
      distance[v] = -1;
    }
    bool candidates_left = false;
    for (const int v : nodes) {
      if (!resolved(v) && lower[v] < radius_bound) {
        candidates_left = true;
        break;
      }
    }
    if (!candidates_left || center.num_bfs >= budget) {
      center.exact = !candidates_left;
      break;
    }
  }
  // Exact: every vertex whose eccentricity could equal the radius is resolved; take the lowest.
  // Capped: the lowest vertex with the smallest upper bound.
  for (const int v : nodes) {
    if (upper[v] == radius_bound) {
      center.vertex = v;
      center.eccentricity = upper[v];
      break;
    }
  }
  return center;
}

}  // namespace

int eccentricity(const Adjacency& graph, int vertex) {
  if (vertex < 0 || vertex >= graph.num_vertices()) {
    throw GraphError(
        fmt::format("eccentricity: vertex {} outside [0, {})", vertex, graph.num_vertices()));
  }
  std::vector<int> distance(graph.num_vertices(), -1), visited;
  return bfs_component(graph, vertex, distance, visited);
}

std::vector<GraphCenter> find_centers(const Adjacency& graph, const std::vector<int>& component,
                                      int num_components, const CenterOptions& options) {
  const int n = graph.num_vertices();
  if (options.exact_max_vertices < 0 || options.max_bfs_large < 1) {
    throw GraphError(fmt::format(
        "find_centers: need exact_max_vertices >= 0 and max_bfs_large >= 1, got {} and {}",
        options.exact_max_vertices, options.max_bfs_large));
  }
  if (static_cast<int>(component.size()) != n) {
    throw GraphError(
        fmt::format("find_centers: {} component labels for {} vertices", component.size(), n));
  }
  // Members of each component, ascending (counting sort), checking the labelling on the way.
  std::vector<int> start(static_cast<std::size_t>(std::max(num_components, 0)) + 1, 0);
  for (int v = 0; v < n; ++v) {
    if (component[v] < 0 || component[v] >= num_components) {
      throw GraphError(fmt::format("find_centers: vertex {} has component {} outside [0, {})", v,
                                   component[v], num_components));
    }
    for (const int* it = graph.begin(v); it != graph.end(v); ++it) {
      if (component[*it] != component[v]) {
        throw GraphError(fmt::format("find_centers: edge ({}, {}) joins components {} and {}", v,
                                     *it, component[v], component[*it]));
      }
    }
    ++start[component[v] + 1];
  }
  for (int c = 0; c < num_components; ++c) {
    if (start[c + 1] == 0) {
      throw GraphError(fmt::format("find_centers: component {} has no vertex", c));
    }
    start[c + 1] += start[c];
  }
  std::vector<int> members(n), fill(start.begin(), start.end() - 1);
  for (int v = 0; v < n; ++v) members[fill[component[v]]++] = v;

  std::vector<int> lower(n), upper(n), distance(n, -1), visited, nodes;
  visited.reserve(n);
  std::vector<GraphCenter> centers(num_components);
  for (int c = 0; c < num_components; ++c) {
    nodes.assign(members.begin() + start[c], members.begin() + start[c + 1]);
    centers[c] = component_center(graph, nodes, options, lower, upper, distance, visited);
    centers[c].component = c;
  }
  return centers;
}

Adjacency coarsen(const Adjacency& graph, const std::vector<int>& distance) {
  const int n = graph.num_vertices();
  if (static_cast<int>(distance.size()) != n) {
    throw GraphError(fmt::format("coarsen: {} distances for {} vertices", distance.size(), n));
  }
  const std::vector<int>& d = distance;
  for (int v = 0; v < n; ++v) {
    for (const int* it = graph.begin(v); it != graph.end(v); ++it) {
      if ((d[v] < 0) != (d[*it] < 0) || std::abs(d[v] - d[*it]) > 1) {
        throw GraphError(fmt::format(
            "coarsen: distances {} and {} of adjacent vertices {} and {} are not BFS distances",
            d[v], d[*it], v, *it));
      }
    }
  }
  auto odd = [&](int v) { return d[v] >= 0 && d[v] % 2 == 1; };
  auto even = [&](int v) { return d[v] >= 0 && d[v] % 2 == 0; };

  // Rule 2: through every odd vertex, join its neighbours at d - 1 to those at d + 1.
  std::vector<Edge> edges;
  for (int v = 0; v < n; ++v) {
    if (!odd(v)) continue;
    for (const int* j = graph.begin(v); j != graph.end(v); ++j) {
      if (d[*j] != d[v] - 1) continue;
      for (const int* k = graph.begin(v); k != graph.end(v); ++k) {
        if (d[*k] == d[v] + 1) edges.push_back({*j, *k});
      }
    }
  }
  const Adjacency rule2 = adjacency_from_edges(n, edges);
  auto rule2_neighbours = [&](int v) { return NeighbourRange{rule2.begin(v), rule2.end(v)}; };

  // The graph grows edge by edge from here (rule 4 tests against the edges it already kept).
  std::vector<std::vector<int>> grown(n);
  for (int v = 0; v < n; ++v) grown[v].assign(rule2.begin(v), rule2.end(v));
  auto grown_neighbours = [&](int v) -> const std::vector<int>& { return grown[v]; };
  auto add = [&](int a, int b) {
    grown[a].push_back(b);
    grown[b].push_back(a);
    edges.push_back({a, b});
  };

  // Rule 3: an odd vertex with no neighbour farther out joins its inner neighbours pairwise
  // when the rule-2 graph leaves them more than 2 hops apart (e.g. around a boundary bulge).
  std::vector<int> inner;
  for (int v = 0; v < n; ++v) {
    if (!odd(v)) continue;
    inner.clear();
    bool has_outer = false;
    for (const int* it = graph.begin(v); it != graph.end(v); ++it) {
      if (d[*it] == d[v] - 1) inner.push_back(*it);
      has_outer = has_outer || d[*it] == d[v] + 1;
    }
    if (has_outer) continue;
    for (std::size_t i = 0; i < inner.size(); ++i) {
      for (std::size_t k = i + 1; k < inner.size(); ++k) {
        if (!within_two_hops(rule2_neighbours, inner[i], inner[k])) add(inner[i], inner[k]);
      }
    }
  }

  // Rule 4: keep an edge between even vertices unless the coarse graph so far already joins
  // them within 2 hops.
  for (int v = 0; v < n; ++v) {
    if (!even(v)) continue;
    for (const int* a = graph.begin(v); a != graph.end(v); ++a) {
      if (even(*a) && !within_two_hops(grown_neighbours, *a, v)) add(*a, v);
    }
  }
  return adjacency_from_edges(n, edges);
}

GraphHierarchy build_hierarchy(const Adjacency& fine, const HierarchyOptions& options) {
  if (options.num_coarse_levels < 0) {
    throw GraphError(fmt::format("build_hierarchy: num_coarse_levels {} must be >= 0",
                                 options.num_coarse_levels));
  }
  const int n = fine.num_vertices();
  GraphHierarchy h;
  h.num_components = connected_components(fine, &h.component);
  if (options.centers.empty()) {
    h.centers = find_centers(fine, h.component, h.num_components, options.center);
  } else {
    if (static_cast<int>(options.centers.size()) != h.num_components) {
      throw GraphError(fmt::format("build_hierarchy: {} centres given for {} components",
                                   options.centers.size(), h.num_components));
    }
    h.centers.resize(h.num_components);
    for (const int v : options.centers) {
      if (v < 0 || v >= n) {
        throw GraphError(fmt::format("build_hierarchy: centre {} outside [0, {})", v, n));
      }
      GraphCenter& c = h.centers[h.component[v]];
      if (c.vertex >= 0) {
        throw GraphError(
            fmt::format("build_hierarchy: centres {} and {} are in one component", c.vertex, v));
      }
      c.component = h.component[v];
      c.vertex = v;
      c.eccentricity = eccentricity(fine, v);
      c.num_bfs = 1;
      c.exact = false;  // not certified minimal: the caller chose it
    }
  }
  std::vector<int> sources;
  for (const GraphCenter& c : h.centers) sources.push_back(c.vertex);

  h.levels.push_back(bidirectional_edges(fine));
  h.level_nodes.emplace_back(n);
  for (int v = 0; v < n; ++v) h.level_nodes[0][v] = v;
  h.vertex_level.assign(n, 0);

  Adjacency current = fine;
  std::vector<int> distance;
  for (int level = 1; level <= options.num_coarse_levels; ++level) {
    // Vertices outside the current level have no neighbours and are no source: distance -1.
    bfs_distances(current, sources, &distance);
    Adjacency coarse = coarsen(current, distance);
    std::vector<int>& nodes = h.level_nodes.emplace_back();
    for (int v = 0; v < n; ++v) {
      if (distance[v] >= 0 && distance[v] % 2 == 0) nodes.push_back(v);
      if (coarse.degree(v) > 0) h.vertex_level[v] = level;
    }
    h.levels.push_back(bidirectional_edges(coarse));
    current = std::move(coarse);
  }
  return h;
}

GraphHierarchy build_hierarchy(const MeshTopology& topology, const HierarchyOptions& options) {
  return build_hierarchy(adjacency_from_topology(topology), options);
}

}  // namespace hood_cloth
