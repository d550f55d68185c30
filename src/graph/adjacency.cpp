#include "hood_cloth/graph/adjacency.h"

#include <fmt/format.h>

#include <algorithm>

#include "hood_cloth/mesh/topology.h"

namespace hood_cloth {

Adjacency adjacency_from_edges(int num_vertices, const std::vector<Edge>& edges) {
  if (num_vertices < 0) {
    throw GraphError(fmt::format("adjacency_from_edges: negative vertex count {}", num_vertices));
  }
  Adjacency g;
  g.offsets.assign(static_cast<std::size_t>(num_vertices) + 1, 0);
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const int u = edges[k][0], v = edges[k][1];
    if (u < 0 || u >= num_vertices || v < 0 || v >= num_vertices) {
      throw GraphError(
          fmt::format("adjacency_from_edges: edge {} ({}, {}) has a vertex outside "
                      "[0, {})",
                      k, u, v, num_vertices));
    }
    if (u == v) {
      throw GraphError(fmt::format("adjacency_from_edges: edge {} is a self loop at {}", k, u));
    }
    ++g.offsets[u + 1];
    ++g.offsets[v + 1];
  }
  for (int v = 0; v < num_vertices; ++v) g.offsets[v + 1] += g.offsets[v];
  std::vector<int> fill(g.offsets.begin(), g.offsets.end() - 1);
  std::vector<int> raw(g.offsets.back());
  for (const Edge& e : edges) {
    raw[fill[e[0]]++] = e[1];
    raw[fill[e[1]]++] = e[0];
  }
  // Sort and deduplicate each list, compacting in place; the offsets shrink accordingly.
  int out = 0;
  for (int v = 0; v < num_vertices; ++v) {
    const auto first = raw.begin() + g.offsets[v], last = raw.begin() + g.offsets[v + 1];
    std::sort(first, last);
    const auto unique_end = std::unique(first, last);
    g.offsets[v] = out;
    for (auto it = first; it != unique_end; ++it) raw[out++] = *it;
  }
  g.offsets[num_vertices] = out;
  raw.resize(out);
  g.neighbors = std::move(raw);
  return g;
}

Adjacency adjacency_from_topology(const MeshTopology& topology) {
  Adjacency g;
  g.offsets = topology.adjacency_offsets;
  if (g.offsets.empty()) g.offsets.push_back(0);
  g.neighbors = topology.adjacency;
  return g;
}

std::vector<Edge> undirected_edges(const Adjacency& graph) {
  std::vector<Edge> edges;
  edges.reserve(graph.num_edges());
  for (int u = 0; u < graph.num_vertices(); ++u) {
    for (const int* it = graph.begin(u); it != graph.end(u); ++it) {
      if (*it > u) edges.push_back({u, *it});
    }
  }
  return edges;
}

namespace {

EdgeSet both_directions(const std::vector<Edge>& edges) {
  EdgeSet set;
  const std::size_t e = edges.size();
  set.senders.resize(2 * e);
  set.receivers.resize(2 * e);
  for (std::size_t k = 0; k < e; ++k) {
    set.senders[k] = set.receivers[k + e] = edges[k][0];
    set.receivers[k] = set.senders[k + e] = edges[k][1];
  }
  return set;
}

}  // namespace

EdgeSet bidirectional_edges(const Adjacency& graph) {
  return both_directions(undirected_edges(graph));
}

EdgeSet mesh_edges(const MeshTopology& topology) {
  // topology.edges are unique with v0 < v1, sorted by (v0, v1): the layout EdgeSet wants.
  std::vector<Edge> edges(topology.edges.size());
  for (std::size_t k = 0; k < edges.size(); ++k) {
    edges[k] = {topology.edges[k].v0, topology.edges[k].v1};
  }
  return both_directions(edges);
}

int connected_components(const Adjacency& graph, std::vector<int>* component) {
  const int n = graph.num_vertices();
  component->assign(n, -1);
  std::vector<int> stack;
  int count = 0;
  for (int s = 0; s < n; ++s) {
    if ((*component)[s] >= 0) continue;
    (*component)[s] = count;
    stack.push_back(s);
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      for (const int* it = graph.begin(u); it != graph.end(u); ++it) {
        if ((*component)[*it] < 0) {
          (*component)[*it] = count;
          stack.push_back(*it);
        }
      }
    }
    ++count;
  }
  return count;
}

void bfs_distances(const Adjacency& graph, const std::vector<int>& sources,
                   std::vector<int>* distance) {
  const int n = graph.num_vertices();
  distance->assign(n, -1);
  std::vector<int> queue;
  queue.reserve(n);
  for (const int s : sources) {
    if (s < 0 || s >= n) {
      throw GraphError(fmt::format("bfs_distances: source {} outside [0, {})", s, n));
    }
    if ((*distance)[s] < 0) {
      (*distance)[s] = 0;
      queue.push_back(s);
    }
  }
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int u = queue[head];
    for (const int* it = graph.begin(u); it != graph.end(u); ++it) {
      if ((*distance)[*it] < 0) {
        (*distance)[*it] = (*distance)[u] + 1;
        queue.push_back(*it);
      }
    }
  }
}

}  // namespace hood_cloth
