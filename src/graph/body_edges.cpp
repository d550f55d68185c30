#include "hood_cloth/graph/body_edges.h"

namespace hood_cloth {

void find_body_edges(const Points& garment, const PointGrid& body_grid, double radius,
                     BodyEdges* edges) {
  edges->garment.clear();
  edges->body.clear();
  for (int i = 0; i < garment.rows(); ++i) {
    const int b = body_grid.nearest(garment.row(i).transpose(), radius);
    if (b >= 0) {
      edges->garment.push_back(i);
      edges->body.push_back(b);
    }
  }
}

BodyEdges find_body_edges(const Points& garment, const PointGrid& body_grid, double radius) {
  BodyEdges edges;
  find_body_edges(garment, body_grid, radius, &edges);
  return edges;
}

}  // namespace hood_cloth
