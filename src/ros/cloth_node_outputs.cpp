// ClothNode: per-garment outputs (marker, GarmentMesh, point cloud) and diagnostics.
#include <fmt/format.h>

#include <algorithm>
#include <boost/make_shared.hpp>
#include <cmath>

#include "cloth_node_impl.h"
#include "hood_cloth/mesh/mesh.h"
#include "hood_cloth/mesh/topology.h"
#include "hood_cloth/model/engine.h"
#include "hood_cloth/ros/msg_conversions.h"
#include "hood_cloth/spatial/triangle_bvh.h"

namespace hood_cloth {

void ClothNode::Impl::setup_outputs() {
  // Readers coming and going switch the body input on and off (lazy_subscribe).
  const ros::SubscriberStatusCallback changed = [this](const ros::SingleSubscriberPublisher&) {
    std::lock_guard<std::mutex> lock(mutex);
    update_subscription();
  };
  outputs.resize(model.garments.size());
  for (size_t g = 0; g < model.garments.size(); ++g) {
    const std::string base = params.output_ns + "/" + model.garments[g].name + "/";
    auto& o = outputs[g];
    if (params.publish_marker) {
      o.marker = nh.advertise<visualization_msgs::Marker>(base + "marker", 2, changed, changed);
    }
    if (params.publish_mesh) o.mesh = nh.advertise<GarmentMesh>(base + "mesh", 5, changed, changed);
    if (params.publish_points) {
      o.points = nh.advertise<sensor_msgs::PointCloud2>(base + "points", 2, changed, changed);
    }
  }
}

void ClothNode::Impl::publish(const ros::Time& stamp, double offset) {
  const double dt = model.config.dt;
  for (size_t g = 0; g < outputs.size(); ++g) {
    auto& o = outputs[g];
    // A topic nobody reads costs nothing: no message is filled for it.
    const bool marker = o.marker && o.marker.getNumSubscribers() > 0;
    const bool mesh = o.mesh && o.mesh.getNumSubscribers() > 0;
    const bool points = o.points && o.points.getNumSubscribers() > 0;
    if (!marker && !mesh && !points) continue;
    const auto& garment = model.garments[g];
    const Points& x_curr = state.x_curr[g];
    o.v = (x_curr - state.x_prev[g]) / dt;
    // The state at the input's own stamp: the last step moved on by its velocity for the
    // offset (0 when the input rate matches the scene's dt, at most one dt otherwise).
    if (offset == 0.0) {
      o.x = x_curr;
    } else {
      o.x = x_curr + offset * o.v;
    }
    if (!o.x.allFinite() || !o.v.allFinite()) {
      // Never publish NaN; the state is checked after every step, so this is a defect.
      note_problem("step", fmt::format("garment '{}': non-finite output withheld", garment.name));
      continue;
    }
    if (mesh || points) vertex_normals(o.x, garment.cloth.faces, o.normals);
    if (mesh) {
      auto msg = boost::make_shared<GarmentMesh>();
      fill_garment_mesh(stamp, world_frame, garment.name, o.x, o.normals, o.v, garment.cloth.faces,
                        *msg);
      o.mesh.publish(msg);
    }
    if (marker) {
      vertex_strain(garment.cloth.topology, garment.cloth.rest, o.x, o.strain);
      auto msg = boost::make_shared<visualization_msgs::Marker>();
      fill_strain_marker(stamp, world_frame, garment.name, o.x, garment.cloth.faces, o.strain,
                         params.strain_color_max, *msg);
      o.marker.publish(msg);
    }
    if (points) {
      auto msg = boost::make_shared<sensor_msgs::PointCloud2>();
      fill_point_cloud(stamp, world_frame, o.x, o.normals, *msg);
      o.points.publish(msg);
    }
    ++stats.published;
  }
}

void ClothNode::Impl::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  std::lock_guard<std::mutex> lock(mutex);
  using diagnostic_msgs::DiagnosticStatus;
  const ros::WallTime now = ros::WallTime::now();
  const double window = std::max((now - stats_since).toSec(), 1e-6);
  const bool running = clock->started() && !sleeping;
  const double rtf = stats.step_seconds > 0 ? stats.sim_seconds / stats.step_seconds : 0.0;

  status.add("state", sleeping            ? "sleeping: no output has readers, body input "
                                            "unsubscribed"
                      : !clock->started() ? "waiting for body frames"
                                          : "running");
  status.add("body input", input_description);
  status.add("solver", solver_description());
  status.add("input frames per s", stats.inputs / window);
  status.add("steps per s", stats.steps / window);
  status.add("step time mean [ms]", stats.steps ? 1e3 * stats.step_seconds / stats.steps : 0.0);
  status.add("step time max [ms]", 1e3 * stats.max_step_seconds);
  status.add("real-time factor (simulated / compute time)", rtf);
  status.add("garment outputs published", stats.published);
  status.add("dropped input frames", stats.dropped);
  status.add("failed steps", stats.failures);
  status.add("resets", stats.resets);
  status.add("simulated time [s]", state.time);

  // Share of garment vertices inside the body: nearest body face within the contact search
  // radius, on its inner side. Built here at the diagnostics rate, not per step.
  const bool has_body = model.body_faces.rows() > 0 && state.body.body.rows() > 0;
  TriangleBVH bvh;
  if (has_body) bvh = TriangleBVH(state.body.body, model.body_faces);
  bool unconverged = false;
  std::string fell_back;  // garments whose last network step Newton replaced
  for (size_t g = 0; g < model.garments.size(); ++g) {
    const auto& name_g = model.garments[g].name;
    const auto& r = state.last_reports[g];
    const Points& x = state.x_curr[g];
    long inside = 0;
    if (has_body) {
      for (Eigen::Index v = 0; v < x.rows(); ++v) {
        const Vec3 p = x.row(v).transpose();
        const NearestFace nf = bvh.nearest(p, model.config.physics.contact_search_radius);
        if (nf.face >= 0 && bvh.face_normal(nf.face).dot(p - nf.point) < 0) ++inside;
      }
    }
    const double max_speed =
        x.rows() > 0 ? ((x - state.x_prev[g]) / model.config.dt).rowwise().norm().maxCoeff() : 0.0;
    unconverged = unconverged || (state.frame > 0 && !r.newton.converged);
    if (r.energy_reported) status.add(name_g + ": energy [J]", r.newton.energy.total());
    if (model.network) {
      // How far the prediction is from the implicit step's optimum (0 there).
      if (r.energy_reported) {
        status.add(name_g + ": potential gradient at the prediction [J/m]", r.newton.gradient_norm);
      }
      status.add(name_g + ": network steps replaced by Newton",
                 g < state.fallback_steps.size() ? state.fallback_steps[g] : 0);
      // The step corrections (~tuning strain_limit, lift_out_of_body), last step.
      if (model.config.network.strain_limit > 0) {
        status.add(name_g + ": edges shortened by the strain limit (last step)",
                   r.strain_limited_edges);
      }
      if (model.config.network.lift_out_of_body) {
        status.add(name_g + ": vertices lifted out of the body (last step)", r.free_lifted);
      }
      if (r.fallback) {
        fell_back +=
            fmt::format("{}{} ({})", fell_back.empty() ? "" : ", ", name_g, r.fallback_reason);
      }
    } else {
      status.add(name_g + ": Newton iterations", r.newton.iterations);
      status.add(name_g + ": contacts added by the refresh (last step)", r.newton.contacts_added);
      status.add(name_g + ": converged",
                 state.frame > 0 ? (r.newton.converged ? "yes" : "no") : "no step yet");
    }
    status.add(name_g + ": vertices inside the body [%]",
               x.rows() > 0 ? 100.0 * static_cast<double>(inside) / x.rows() : 0.0);
    status.add(name_g + ": max penetration [mm]", 1e3 * r.max_penetration);
    status.add(name_g + ": max edge strain [%]", 100.0 * r.max_edge_strain);
    status.add(name_g + ": max vertex speed [m/s]", max_speed);
    status.add(name_g + ": pin sets", model.garments[g].pins.size());
    status.add(name_g + ": asleep (rest switch)", r.asleep ? "yes" : "no");
  }

  if (stats.failures > 0) {
    status.summaryf(DiagnosticStatus::ERROR,
                    "%ld failed step(s): publishing the last good state; "
                    "last problem: %s",
                    stats.failures, stats.last_problem.c_str());
  } else if (stats.dropped > 0) {
    status.summaryf(DiagnosticStatus::WARN, "%ld input frame(s) dropped; last problem: %s",
                    stats.dropped, stats.last_problem.c_str());
  } else if (running && stats.steps > 0 && rtf < 1.0) {
    status.summaryf(DiagnosticStatus::WARN, "slower than real time (factor %.2f)", rtf);
  } else if (!fell_back.empty()) {
    status.summaryf(DiagnosticStatus::WARN,
                    "the network's last step was rejected and replaced by Newton's for: %s",
                    fell_back.c_str());
  } else if (running && unconverged) {
    status.summary(DiagnosticStatus::WARN, "Newton did not converge in the last step");
  } else if (sleeping) {
    status.summary(DiagnosticStatus::OK, "sleeping (no readers)");
  } else if (!clock->started()) {
    status.summary(DiagnosticStatus::OK, "waiting for body frames");
  } else {
    status.summary(DiagnosticStatus::OK, "running");
  }
  stats = NodeStats();  // counters are per diagnostics window
  stats_since = now;
}

std::string ClothNode::Impl::solver_description() const {
  if (!model.network) return "newton";
  if (!sim || !sim->engine()) {
    return fmt::format("network ({}, {} engine thread(s), solver.precision {})",
                       model.config.network.weights, model.config.network.threads,
                       model.config.network.precision);
  }
  const EngineStats& engine_stats = sim->engine()->stats();
  const NetworkSolverConfig& network = model.config.network;
  const std::string corrections = network.describe_step_corrections();
  return fmt::format("network ({}, {} engine thread(s), {} kernels{}{})", network.weights,
                     engine_stats.threads, describe_kernels(engine_stats),
                     corrections.empty() ? "" : ", ", corrections);
}

}  // namespace hood_cloth
