#include "hood_cloth/sim/steps_csv.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <utility>

namespace hood_cloth {
namespace fs = std::filesystem;
namespace {

// Links are reported within 5 cm of the body (the distance the probe of the physics acceptance
// run's analysis used).
constexpr double kReportRadius = 0.05;

}  // namespace

StepsCsv::StepsCsv(const SceneModel& model, std::string path)
    : model_(model), path_(std::move(path)), partial_(path_ + ".partial") {
  std::error_code error;
  if (fs::path(path_).has_parent_path())
    fs::create_directories(fs::path(path_).parent_path(), error);
  if (error) {
    throw Error(
        fmt::format("{}: cannot create the steps CSV's folder: {}", path_, error.message()));
  }
  out_.open(partial_);
  if (!out_) throw Error(fmt::format("{}: cannot write the steps CSV", partial_));
  out_ << "step,time_s,garment,newton_iterations,converged,relative_residual,energy_j,"
          "max_stretch,stretch_v0,stretch_v1,max_compression,max_penetration_mm,"
          "deepest_vertex,finite,asleep,fallback,deepest_link,stretch_link,"
          "stretch_link_distance_mm,contacts_added,max_free_penetration_mm,compression_v0,"
          "compression_v1,compression_link,compression_link_distance_mm,inside_vertices,"
          "pins_lifted,max_pin_lift_mm,substeps,free_lifted,max_free_lift_mm,strain_limited_edges,"
          "stretch_before_limit\n";
}

StepsCsv::~StepsCsv() {
  if (out_.is_open()) discard();
}

void StepsCsv::write(const Simulator& sim, const SceneState& state) {
  static const std::vector<int> kNoLinks;
  const std::vector<int>& vertex_link = model_.body ? model_.body->vertex_link() : kNoLinks;
  const TriangleBVH* body = sim.body_bvh();
  const auto link_name = [&](int link) {
    return link >= 0 ? model_.body->link_names()[static_cast<size_t>(link)] : std::string();
  };
  for (size_t g = 0; g < model_.garments.size(); ++g) {
    const GarmentStepReport& r = state.last_reports[g];
    const auto& edges = model_.garments[g].cloth.topology.edges;
    const Points& x = state.x_curr[g];
    const auto edge_at = [&](int k) {
      return k >= 0 && static_cast<size_t>(k) < edges.size() ? &edges[static_cast<size_t>(k)]
                                                             : nullptr;
    };
    // The link nearest an edge's midpoint, and the midpoint's signed distance to it (mm); empty
    // when no body is that near.
    const auto edge_link = [&](const auto* e) -> std::pair<std::string, std::string> {
      if (e == nullptr || body == nullptr || !r.finite) return {};
      const NearestLink near = nearest_body_link(0.5 * (x.row(e->v0) + x.row(e->v1)).transpose(),
                                                 *body, vertex_link, kReportRadius);
      if (near.face < 0) return {};
      return {link_name(near.link), fmt::format("{:.1f}", 1e3 * near.distance)};
    };
    const auto* stretched = edge_at(r.stretch_edge);
    const auto* compressed = edge_at(r.compression_edge);
    std::string deepest_link;
    if (body != nullptr && r.finite && r.deepest_vertex >= 0 && r.deepest_vertex < x.rows()) {
      deepest_link = link_name(
          nearest_body_link(x.row(r.deepest_vertex).transpose(), *body, vertex_link, kReportRadius)
              .link);
    }
    const auto [stretch_link, stretch_distance] = edge_link(stretched);
    const auto [compression_link, compression_distance] = edge_link(compressed);
    // hood_eval's measure of the acceptance (its share of the vertices per frame); -1: no body.
    const int inside = body != nullptr && r.finite ? r.inside_vertices : -1;
    const double residual = r.newton.initial_gradient_norm > 0
                                ? r.newton.gradient_norm / r.newton.initial_gradient_norm
                                : 0.0;
    out_ << fmt::format(
        "{},{:.6f},{},{},{:d},{:.3g},{:.6g},{:.5f},{},{},{:.5f},{:.3f},{},{:d},{:d},{:d},{},{},"
        "{},{},{:.3f},{},{},{},{},{},{},{:.3f},{},{},{:.3f},{},{:.5f}\n",
        state.frame, state.time, model_.garments[g].name, r.newton.iterations, r.newton.converged,
        residual, r.energy_reported ? r.newton.energy.total() : std::nan(""), r.max_edge_stretch,
        stretched ? stretched->v0 : -1, stretched ? stretched->v1 : -1, r.max_edge_compression,
        1e3 * r.max_penetration, r.deepest_vertex, r.finite, r.asleep, r.fallback, deepest_link,
        stretch_link, stretch_distance, r.newton.contacts_added, 1e3 * r.max_free_penetration,
        compressed ? compressed->v0 : -1, compressed ? compressed->v1 : -1, compression_link,
        compression_distance, inside, r.pins_lifted, 1e3 * r.max_pin_lift, r.substeps,
        r.free_lifted, 1e3 * r.max_free_lift, r.strain_limited_edges, r.stretch_before_limit);
  }
}

void StepsCsv::finish() {
  out_.close();
  if (!out_) {
    discard();
    throw Error(fmt::format("{}: writing the steps CSV failed", partial_));
  }
  fs::rename(partial_, path_);
}

void StepsCsv::discard() {
  out_.close();
  std::error_code ignored;
  fs::remove(partial_, ignored);
}

}  // namespace hood_cloth
