#include "hood_cloth/peers/peer.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hood_cloth/sim/simulator.h"

namespace hood_cloth::peers {

void validate(const PeerScene& scene, const std::string& peer) {
  const auto fail = [&](const std::string& what) {
    throw PeerError(fmt::format("{} peer: garment '{}': {}", peer, scene.name, what));
  };
  const Eigen::Index n = scene.rest.vertices.rows();
  if (n == 0 || scene.rest.faces.rows() == 0) {
    fail(fmt::format("empty rest mesh ({} vertices, {} triangles)", n, scene.rest.faces.rows()));
  }
  if (!scene.rest.vertices.allFinite()) fail("rest mesh has non-finite vertices");
  if (scene.rest.faces.minCoeff() < 0 || scene.rest.faces.maxCoeff() >= n) {
    fail(fmt::format("rest mesh triangle index out of range ({} vertices)", n));
  }
  if (!(std::isfinite(scene.dt) && scene.dt > 0)) {
    fail(fmt::format("dt must be finite and > 0 (got {})", scene.dt));
  }
  if (!(std::isfinite(scene.gravity) && std::isfinite(scene.friction) && scene.friction >= 0)) {
    fail("gravity and friction must be finite (friction >= 0)");
  }
  const Material& m = scene.material;
  if (!(m.area_density > 0 && std::isfinite(m.area_density))) {
    fail(fmt::format("material area_density must be finite and > 0 (got {})", m.area_density));
  }
  const int frames = static_cast<int>(scene.rest_frames.size());
  for (const PeerPin& pin : scene.pins) {
    if (pin.frame < 0 || pin.frame >= frames) {
      fail(fmt::format("pin set '{}': frame index {} out of range ({} frames)", pin.name, pin.frame,
                       frames));
    }
    if (pin.local.rows() != static_cast<Eigen::Index>(pin.vertices.size())) {
      fail(fmt::format("pin set '{}': {} local positions for {} vertices", pin.name,
                       pin.local.rows(), pin.vertices.size()));
    }
    for (const int v : pin.vertices) {
      if (v < 0 || v >= n) {
        fail(fmt::format("pin set '{}': pinned vertex {} out of range ({} vertices)", pin.name, v,
                         n));
      }
    }
  }
  for (const PeerBodyPart& part : scene.body) {
    if (part.frame < 0 || part.frame >= frames) {
      fail(fmt::format("body part '{}': frame index {} out of range ({} frames)", part.name,
                       part.frame, frames));
    }
    if (part.mesh.vertices.rows() < 4 || !part.mesh.vertices.allFinite()) {
      fail(fmt::format("body part '{}': needs at least 4 finite vertices (got {})", part.name,
                       part.mesh.vertices.rows()));
    }
  }
}

std::optional<FlatRectangle> fit_flat_rectangle(const TriMesh& mesh) {
  if (mesh.vertices.rows() < 4 || mesh.faces.rows() < 2) return std::nullopt;
  const Vec3 centre = mesh.vertices.colwise().mean().transpose();
  const Eigen::MatrixXd d = mesh.vertices.rowwise() - centre.transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(d.transpose() * d);
  const Vec3 normal = eig.eigenvectors().col(0);
  if ((d * normal).cwiseAbs().maxCoeff() > 1e-6) return std::nullopt;
  double area = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  // The bounding box along each edge direction of the first triangles: a square's principal
  // axes are any pair, so the sides come from the boundary's edges, found among the first faces.
  double best = std::numeric_limits<double>::infinity();
  FlatRectangle fit;
  for (Eigen::Index f = 0; f < std::min<Eigen::Index>(mesh.faces.rows(), 64); ++f) {
    for (int k = 0; k < 3; ++k) {
      Vec3 u = (mesh.vertices.row(mesh.faces(f, (k + 1) % 3)) - mesh.vertices.row(mesh.faces(f, k)))
                   .transpose();
      u -= u.dot(normal) * normal;
      if (u.norm() < 1e-12) continue;
      u.normalize();
      const Vec3 v = normal.cross(u);
      const Eigen::VectorXd pu = d * u, pv = d * v;
      const double lu = pu.maxCoeff() - pu.minCoeff(), lv = pv.maxCoeff() - pv.minCoeff();
      if (lu * lv < best - 1e-12) {
        best = lu * lv;
        fit.u = u;
        fit.v = v;
        fit.length_u = lu;
        fit.length_v = lv;
        fit.centre = centre + 0.5 * (pu.maxCoeff() + pu.minCoeff()) * u +
                     0.5 * (pv.maxCoeff() + pv.minCoeff()) * v;
      }
    }
  }
  if (!std::isfinite(best) || std::abs(best - area) > 0.01 * area) return std::nullopt;
  return fit;
}

bool is_flat_rectangle(const TriMesh& mesh) { return fit_flat_rectangle(mesh).has_value(); }

void check_step_frames(const std::string& peer, const PeerScene& scene, size_t given,
                       size_t expected) {
  if (given != expected) {
    throw PeerError(fmt::format("{} peer: garment '{}': {} frame poses for {} frames", peer,
                                scene.name, given, expected));
  }
}

PeerScene peer_scene(const SceneModel& model, int garment) {
  if (garment < 0 || garment >= static_cast<int>(model.garments.size())) {
    throw Error(fmt::format("peer_scene: garment index {} out of range ({} garments)", garment,
                            model.garments.size()));
  }
  const GarmentModel& g = model.garments[static_cast<size_t>(garment)];
  PeerScene s;
  s.name = g.name;
  s.rest = TriMesh{g.cloth.rest, g.cloth.faces};
  s.material = g.cloth.material;
  s.thickness = model.config.physics.thickness;
  s.gravity = model.config.physics.gravity;
  s.friction = model.config.physics.friction_mu;
  s.dt = model.config.dt;
  for (const PinSet& p : g.pins) s.pins.push_back({p.name, p.frame, p.vertices, p.local});
  s.rest_frames = rest_frame(model).frames;
  if (model.body_sequence) {
    throw PeerError(fmt::format(
        "peer_scene: {}: garment '{}': a mesh-sequence body has no rigid links for the peers",
        model.config.path, g.name));
  }
  if (model.body) {
    const BodyModel& body = *model.body;
    const std::vector<int>& link = body.vertex_link();
    const int links = static_cast<int>(body.link_names().size());
    std::vector<std::vector<int>> members(static_cast<size_t>(links));
    for (int v = 0; v < body.num_vertices(); ++v) {
      members[static_cast<size_t>(link[static_cast<size_t>(v)])].push_back(v);
    }
    for (int l = 0; l < links; ++l) {
      const auto& vs = members[static_cast<size_t>(l)];
      if (vs.empty()) continue;
      PeerBodyPart part;
      part.name = body.link_names()[static_cast<size_t>(l)];
      part.frame = l;  // body links come first in SceneModel::frame_names
      part.mesh.vertices.resize(static_cast<Eigen::Index>(vs.size()), 3);
      for (size_t i = 0; i < vs.size(); ++i) {
        part.mesh.vertices.row(static_cast<Eigen::Index>(i)) = body.local_vertices().row(vs[i]);
      }
      std::vector<Eigen::Vector3i> faces;
      for (Eigen::Index f = 0; f < body.faces().rows(); ++f) {
        if (link[static_cast<size_t>(body.faces()(f, 0))] != l) continue;
        faces.emplace_back(body.faces()(f, 0) - vs.front(), body.faces()(f, 1) - vs.front(),
                           body.faces()(f, 2) - vs.front());
      }
      part.mesh.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
      for (size_t f = 0; f < faces.size(); ++f) {
        part.mesh.faces.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
      }
      s.body.push_back(std::move(part));
    }
  }
  return s;
}

}  // namespace hood_cloth::peers
