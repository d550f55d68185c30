#include <fmt/format.h>
#include <fmt/printf.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>

#include "hood_cloth/body/body_model.h"

namespace hood_cloth {
namespace {

// Exactly one integer conversion (literal "%%" aside): anything else in a user-given printf
// pattern would either never change with the frame number or not format an int.
void check_pattern(const std::string& pattern) {
  static const std::regex valid(R"(^([^%]|%%)*%[-+ 0#]*[0-9]*[diu]([^%]|%%)*$)");
  if (!std::regex_match(pattern, valid)) {
    throw Error(fmt::format(
        "body mesh pattern '{}' needs exactly one integer conversion such as %04d", pattern));
  }
}

std::string frame_path(const std::string& pattern, int frame) {
  return fmt::sprintf(pattern, frame);
}

bool file_exists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

}  // namespace

Points body_velocity(const Points& x0, const Points& x1, double dt) {
  if (x0.rows() != x1.rows()) {
    throw Error(fmt::format("body_velocity: poses have {} and {} vertices", x0.rows(), x1.rows()));
  }
  if (!std::isfinite(dt) || dt <= 0) {
    throw Error(fmt::format("body_velocity: dt must be finite and > 0, got {}", dt));
  }
  return (x1 - x0) / dt;
}

BodyMeshSequence BodyMeshSequence::from_files(const std::string& pattern, double fps,
                                              const MeshLoadOptions& options) {
  if (!std::isfinite(fps) || fps <= 0) {
    throw Error(
        fmt::format("body mesh pattern '{}': fps must be finite and > 0, got {}", pattern, fps));
  }
  check_pattern(pattern);
  int frame = file_exists(frame_path(pattern, 0)) ? 0 : 1;
  const std::string first = frame_path(pattern, frame);
  if (!file_exists(first)) {
    throw Error(fmt::format("body mesh pattern '{}': no file for frame 0 ('{}') or 1 ('{}')",
                            pattern, frame_path(pattern, 0), first));
  }
  BodyMeshSequence seq;
  for (std::string path = first; file_exists(path); path = frame_path(pattern, ++frame)) {
    TriMesh mesh = load_mesh(path, options);
    if (seq.frames.empty()) {
      seq.faces = std::move(mesh.faces);
    } else if (mesh.vertices.rows() != seq.frames.front().rows() ||
               mesh.faces.rows() != seq.faces.rows() || mesh.faces != seq.faces) {
      throw Error(fmt::format(
          "body mesh '{}': topology differs from the first frame '{}' ({} vertices, {} "
          "triangles vs {}, {}{})",
          path, first, mesh.num_vertices(), mesh.num_faces(), seq.frames.front().rows(),
          seq.faces.rows(), mesh.faces.rows() == seq.faces.rows() ? ", the triangles differ" : ""));
    }
    seq.times.push_back(static_cast<double>(seq.frames.size()) / fps);
    seq.frames.push_back(std::move(mesh.vertices));
  }
  return seq;
}

void BodyMeshSequence::sample(double t, Points& out) const {
  if (frames.empty() || frames.size() != times.size()) {
    throw Error(fmt::format("body mesh sequence: {} frames and {} times, need as many and >= 1",
                            frames.size(), times.size()));
  }
  if (std::isnan(t)) throw Error("body mesh sequence: sample time is NaN");
  const auto next = std::upper_bound(times.begin(), times.end(), t);
  if (next == times.begin() || next == times.end()) {
    const Points& end = next == times.begin() ? frames.front() : frames.back();
    out = end;  // Eigen reallocates only when the size differs
    return;
  }
  const size_t k = static_cast<size_t>(next - times.begin()) - 1;
  const Points& a = frames[k];
  const Points& b = frames[k + 1];
  if (a.rows() != b.rows()) {
    throw Error(fmt::format("body mesh sequence: frames {} and {} have {} and {} vertices", k,
                            k + 1, a.rows(), b.rows()));
  }
  const double w = (t - times[k]) / (times[k + 1] - times[k]);
  out = (1.0 - w) * a + w * b;
}

}  // namespace hood_cloth
