#include "hood_cloth/ros/msg_conversions.h"

#include <fmt/format.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace hood_cloth {
namespace {

void check_rows(const char* what, const Points& x, const Points& other, const char* other_name) {
  if (other.rows() != x.rows()) {
    throw Error(fmt::format("{}: {} has {} rows for {} vertices", what, other_name, other.rows(),
                            x.rows()));
  }
}

void check_faces(const char* what, const Points& x, const Triangles& faces) {
  if (faces.size() > 0 && (faces.minCoeff() < 0 || faces.maxCoeff() >= x.rows())) {
    throw Error(fmt::format("{}: face index out of range for {} vertices", what, x.rows()));
  }
}

}  // namespace

void fill_garment_mesh(const ros::Time& stamp, const std::string& frame_id,
                       const std::string& garment, const Points& x, const Points& normals,
                       const Points& velocity, const Triangles& faces, GarmentMesh& msg) {
  check_rows("fill_garment_mesh", x, normals, "normals");
  check_rows("fill_garment_mesh", x, velocity, "velocity");
  check_faces("fill_garment_mesh", x, faces);
  msg.header.stamp = stamp;
  msg.header.frame_id = frame_id;
  msg.garment_name = garment;
  const auto n = static_cast<size_t>(x.rows());
  msg.vertices.resize(n);
  msg.normals.resize(n);
  msg.velocities.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    msg.vertices[i].x = x(r, 0);
    msg.vertices[i].y = x(r, 1);
    msg.vertices[i].z = x(r, 2);
    msg.normals[i].x = normals(r, 0);
    msg.normals[i].y = normals(r, 1);
    msg.normals[i].z = normals(r, 2);
    msg.velocities[i].x = velocity(r, 0);
    msg.velocities[i].y = velocity(r, 1);
    msg.velocities[i].z = velocity(r, 2);
  }
  msg.triangles.assign(faces.data(), faces.data() + faces.size());
}

void vertex_strain(const MeshTopology& topology, const Points& rest, const Points& x,
                   Eigen::VectorXd& strain) {
  check_rows("vertex_strain", rest, x, "positions");
  if (strain.size() != x.rows()) strain.resize(x.rows());
  strain.setZero();
  for (const auto& e : topology.edges) {
    const double l0 = (rest.row(e.v0) - rest.row(e.v1)).norm();
    if (!(l0 > 0)) continue;
    const double s = std::abs((x.row(e.v0) - x.row(e.v1)).norm() / l0 - 1.0);
    strain[e.v0] = std::max(strain[e.v0], s);
    strain[e.v1] = std::max(strain[e.v1], s);
  }
}

std_msgs::ColorRGBA strain_color(double strain, double max_strain) {
  // Piecewise-linear ramp through five stops, evenly spaced over [0, max_strain].
  static constexpr std::array<std::array<float, 3>, 5> kStops = {{{0.15f, 0.35f, 0.95f},
                                                                  {0.10f, 0.80f, 0.90f},
                                                                  {0.20f, 0.85f, 0.25f},
                                                                  {0.95f, 0.85f, 0.15f},
                                                                  {0.90f, 0.15f, 0.10f}}};
  double u = max_strain > 0 ? strain / max_strain : (strain > 0 ? 1.0 : 0.0);
  u = std::isfinite(u) ? std::clamp(u, 0.0, 1.0) : 1.0;
  const double s = u * (kStops.size() - 1);
  const auto i = std::min(static_cast<size_t>(s), kStops.size() - 2);
  const auto w = static_cast<float>(s - static_cast<double>(i));
  std_msgs::ColorRGBA c;
  c.r = (1 - w) * kStops[i][0] + w * kStops[i + 1][0];
  c.g = (1 - w) * kStops[i][1] + w * kStops[i + 1][1];
  c.b = (1 - w) * kStops[i][2] + w * kStops[i + 1][2];
  c.a = 1.0f;
  return c;
}

void fill_strain_marker(const ros::Time& stamp, const std::string& frame_id,
                        const std::string& garment, const Points& x, const Triangles& faces,
                        const Eigen::VectorXd& strain, double max_strain,
                        visualization_msgs::Marker& msg) {
  if (strain.size() != x.rows()) {
    throw Error(fmt::format("fill_strain_marker: {} strain values for {} vertices", strain.size(),
                            x.rows()));
  }
  check_faces("fill_strain_marker", x, faces);
  msg.header.stamp = stamp;
  msg.header.frame_id = frame_id;
  msg.ns = garment;
  msg.id = 0;
  msg.type = visualization_msgs::Marker::TRIANGLE_LIST;
  msg.action = visualization_msgs::Marker::ADD;
  msg.pose.orientation.w = 1.0;
  msg.scale.x = msg.scale.y = msg.scale.z = 1.0;
  msg.color.r = msg.color.g = msg.color.b = msg.color.a = 1.0f;
  msg.frame_locked = false;
  const auto corners = static_cast<size_t>(faces.size());
  msg.points.resize(corners);
  msg.colors.resize(corners);
  for (size_t k = 0; k < corners; ++k) {
    const int v = faces.data()[k];
    msg.points[k].x = x(v, 0);
    msg.points[k].y = x(v, 1);
    msg.points[k].z = x(v, 2);
    msg.colors[k] = strain_color(strain[v], max_strain);
  }
}

void fill_point_cloud(const ros::Time& stamp, const std::string& frame_id, const Points& x,
                      const Points& normals, sensor_msgs::PointCloud2& msg) {
  check_rows("fill_point_cloud", x, normals, "normals");
  msg.header.stamp = stamp;
  msg.header.frame_id = frame_id;
  sensor_msgs::PointCloud2Modifier modifier(msg);
  modifier.setPointCloud2Fields(
      6, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z", 1,
      sensor_msgs::PointField::FLOAT32, "normal_x", 1, sensor_msgs::PointField::FLOAT32, "normal_y",
      1, sensor_msgs::PointField::FLOAT32, "normal_z", 1, sensor_msgs::PointField::FLOAT32);
  modifier.resize(static_cast<size_t>(x.rows()));
  msg.height = 1;
  msg.width = static_cast<uint32_t>(x.rows());
  msg.is_dense = true;
  sensor_msgs::PointCloud2Iterator<float> px(msg, "x"), nx(msg, "normal_x");
  for (Eigen::Index i = 0; i < x.rows(); ++i, ++px, ++nx) {
    for (int c = 0; c < 3; ++c) {
      px[c] = static_cast<float>(x(i, c));
      nx[c] = static_cast<float>(normals(i, c));
    }
  }
}

}  // namespace hood_cloth
