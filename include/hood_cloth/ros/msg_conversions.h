// Garment states as ROS messages: hood_cloth/GarmentMesh, an rviz TRIANGLE_LIST marker coloured
// by strain, a sensor_msgs/PointCloud2 of vertices with normals. Shared by the node and the bag
// writer. Positions are in the message's frame_id (the scene's world frame), metres.
#pragma once

#include <hood_cloth/GarmentMesh.h>
#include <ros/time.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/ColorRGBA.h>
#include <visualization_msgs/Marker.h>

#include <string>

#include "hood_cloth/core/types.h"
#include "hood_cloth/mesh/topology.h"

namespace hood_cloth {

/// Fills `msg` with one garment's state at `stamp`: positions `x` (N x 3, m), unit vertex
/// `normals` (N x 3), `velocity` (N x 3, m/s) and `faces` (F x 3 indices into x). Vectors are
/// resized, so a reused message allocates only when the size changes. Throws Error when the
/// shapes disagree.
void fill_garment_mesh(const ros::Time& stamp, const std::string& frame_id,
                       const std::string& garment, const Points& x, const Points& normals,
                       const Points& velocity, const Triangles& faces, GarmentMesh& msg);

/// Per-vertex strain of positions `x` against the rest positions `rest` (both N x 3, m): the
/// largest |l / l_rest - 1| over the mesh edges at the vertex (0 for a vertex on no edge).
/// `strain` is resized to N only when its size differs. Edges of zero rest length are skipped.
/// Throws Error when x and rest differ in shape.
void vertex_strain(const MeshTopology& topology, const Points& rest, const Points& x,
                   Eigen::VectorXd& strain);

/// Colour of a strain value on a blue (0) - cyan - green - yellow - red (>= `max_strain`) ramp,
/// opaque. A max_strain that is not > 0 maps everything above 0 to red.
std_msgs::ColorRGBA strain_color(double strain, double max_strain);

/// Fills `msg` as an rviz TRIANGLE_LIST marker (namespace = `garment`, id 0, identity pose,
/// unit scale) with 3 points per face of `x` (N x 3, m) and per-point colours from `strain`
/// (N, see vertex_strain) through strain_color(). Throws Error when the shapes disagree.
void fill_strain_marker(const ros::Time& stamp, const std::string& frame_id,
                        const std::string& garment, const Points& x, const Triangles& faces,
                        const Eigen::VectorXd& strain, double max_strain,
                        visualization_msgs::Marker& msg);

/// Fills `msg` as an unorganised cloud (height 1, width N, dense) with float32 fields x, y, z
/// (m) and normal_x, normal_y, normal_z (unit) from `x` and `normals` (both N x 3). Throws Error
/// when the shapes disagree.
void fill_point_cloud(const ros::Time& stamp, const std::string& frame_id, const Points& x,
                      const Points& normals, sensor_msgs::PointCloud2& msg);

}  // namespace hood_cloth
