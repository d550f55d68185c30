// Helpers of the assets tests: temporary folders, the mannequin loaded through BodyModel, and
// signed distances to the posed body.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../common/temp_dir.h"
#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth::assets::test {

using hood_cloth::testing::TempDir;

/// The default mannequin written as the package lays it out (<root>/data/mannequin) in a
/// temporary folder and parsed by BodyModel, resolving package://hood_cloth to that root.
/// Written once per test binary: the tests only read it.
inline const BodyModel& mannequin_body() {
  static TempDir dir;
  static const BodyModel body = [] {
    const auto urdf_dir = dir.path() / "data" / "mannequin";
    write_mannequin(urdf_dir.string());
    BodyLoadOptions options;
    options.package_paths["hood_cloth"] = dir.path().string();
    return BodyModel::from_urdf_file((urdf_dir / "mannequin.urdf").string(), options);
  }();
  return body;
}

/// Signed distance (m, negative inside) to a posed body made of closed convex link meshes:
/// the minimum over links of the distance to the link's nearest face, signed by that face's
/// outward normal. Per link, because the links overlap: a point inside one link may be nearer
/// to another link's surface.
class BodyDistance {
 public:
  BodyDistance(const BodyModel& body, const Eigen::VectorXd& q, const Isometry& root) {
    Points x;
    body.pose(q, root, x);
    const auto& links = body.vertex_link();
    std::map<int, std::vector<int>> faces_of_link;
    for (int f = 0; f < body.faces().rows(); ++f)
      faces_of_link[links[body.faces()(f, 0)]].push_back(f);
    std::vector<int> local(static_cast<size_t>(body.num_vertices()), -1);
    for (const auto& [link, faces] : faces_of_link) {
      std::vector<int> globals;
      Triangles tri(static_cast<Eigen::Index>(faces.size()), 3);
      for (size_t i = 0; i < faces.size(); ++i) {
        for (int k = 0; k < 3; ++k) {
          const int v = body.faces()(faces[i], k);
          if (local[static_cast<size_t>(v)] < 0) {
            local[static_cast<size_t>(v)] = static_cast<int>(globals.size());
            globals.push_back(v);
          }
          tri(static_cast<Eigen::Index>(i), k) = local[static_cast<size_t>(v)];
        }
      }
      Points lx(static_cast<Eigen::Index>(globals.size()), 3);
      for (size_t i = 0; i < globals.size(); ++i)
        lx.row(static_cast<Eigen::Index>(i)) = x.row(globals[i]);
      bvhs_.push_back(std::make_unique<TriangleBVH>(lx, tri));
      link_names_.push_back(body.link_names()[static_cast<size_t>(link)]);
    }
  }
  /// Signed distance of p, or `max_distance` when no link surface is that close.
  double operator()(const Vec3& p, double max_distance, std::string* link = nullptr) const {
    double best = max_distance;
    for (size_t i = 0; i < bvhs_.size(); ++i) {
      const NearestFace n = bvhs_[i]->nearest(p, max_distance);
      if (n.face < 0) continue;
      const double sign = (p - n.point).dot(bvhs_[i]->face_normal(n.face)) < 0 ? -1.0 : 1.0;
      const double d = sign * n.distance;
      if (d < best) {
        best = d;
        if (link) *link = link_names_[i];
      }
    }
    return best;
  }

 private:
  std::vector<std::unique_ptr<TriangleBVH>> bvhs_;
  std::vector<std::string> link_names_;
};

}  // namespace hood_cloth::assets::test
