// Basic types shared by every part of hood_cloth. Units are SI (metres, seconds, kilograms);
// frames are z-up (REP-103) unless a function says otherwise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace hood_cloth {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Isometry = Eigen::Isometry3d;

/// N x 3 array of points, one row per vertex, metres.
using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// F x 3 array of vertex indices, one row per triangle, counter-clockwise seen from outside.
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// A triangle mesh: vertices (metres) and triangles (indices into vertices).
struct TriMesh {
  Points vertices;
  Triangles faces;

  int num_vertices() const { return static_cast<int>(vertices.rows()); }
  int num_faces() const { return static_cast<int>(faces.rows()); }
};

/// Base of every error hood_cloth throws on bad input; what() names the input and the reason.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hood_cloth
