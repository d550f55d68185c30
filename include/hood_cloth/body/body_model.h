// Articulated bodies from URDF: link meshes, joints, forward kinematics, the posed body mesh.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for a URDF (or its meshes) that cannot be used; what() names the file and the reason.
class UrdfError : public Error {
 public:
  using Error::Error;
};

struct BodyLoadOptions {
  /// Use <collision> geometry where a link has it, else <visual>; false: the reverse.
  bool prefer_collision = true;
  /// Where `package://NAME/...` URIs point: NAME -> directory. Unlisted packages are looked up
  /// in ROS_PACKAGE_PATH.
  std::map<std::string, std::string> package_paths;
  /// Tessellation of cylinder and sphere primitives: segments around the axis (>= 3).
  int primitive_segments = 24;
};

/// One movable joint of the body (revolute, continuous or prismatic).
struct BodyJoint {
  std::string name;
  std::string type;          ///< "revolute", "continuous" or "prismatic"
  double lower = 0, upper = 0;  ///< limits (rad or m); continuous: -inf..inf
  double velocity_limit = 0;    ///< rad/s or m/s, 0 when the URDF gives none
};

/// An immutable articulated body: a tree of links, each with a closed triangle mesh in its own
/// frame, and the joints between them. Pose it with pose().
class BodyModel {
 public:
  /// Parses a URDF file. Relative and file:// mesh paths resolve against the file's folder.
  /// Throws UrdfError naming `path` on XML/URDF errors, unknown joint types (floating, planar),
  /// missing or invalid meshes, links with no geometry in a chain that carries geometry is fine.
  static BodyModel from_urdf_file(const std::string& path, const BodyLoadOptions& options = {});
  /// Parses URDF XML (e.g. robot_description); `base_dir` resolves relative mesh paths, `name`
  /// is used in error messages.
  static BodyModel from_urdf_string(const std::string& xml, const std::string& base_dir,
                                    const std::string& name, const BodyLoadOptions& options = {});

  const std::string& name() const { return name_; }
  const std::string& root_link() const { return link_names_.front(); }
  const std::vector<std::string>& link_names() const { return link_names_; }
  const std::vector<BodyJoint>& joints() const { return joints_; }
  /// Index of the movable joint called `name`, or -1.
  int joint_index(const std::string& name) const;

  /// Link frames in the world for joint positions `q` (one per joints(), rad or m; values are
  /// used as given, not clamped) and the root link's pose `root` in the world.
  /// Returns one transform per link_names(). Throws Error when q has the wrong size or NaNs.
  std::vector<Isometry> link_poses(const Eigen::VectorXd& q, const Isometry& root) const;

  /// The posed body as one mesh: writes num_vertices() x 3 world positions into `out` (resized
  /// only when its size differs).
  void pose(const Eigen::VectorXd& q, const Isometry& root, Points& out) const;

  /// Rest-frame mesh data of the merged body: triangles and the link index of each vertex.
  const Triangles& faces() const { return faces_; }
  const std::vector<int>& vertex_link() const { return vertex_link_; }
  int num_vertices() const { return static_cast<int>(local_vertices_.rows()); }

 private:
  struct Link {
    int parent = -1;          // parent link index, -1 for the root
    int joint = -1;           // movable joint index, -1 for fixed joints and the root
    Isometry origin = Isometry::Identity();  // joint origin in the parent frame
    Vec3 axis = Vec3::UnitX();
    bool prismatic = false;
  };
  std::string name_;
  std::vector<std::string> link_names_;  // topological order: parents before children
  std::vector<Link> links_;
  std::vector<BodyJoint> joints_;
  Points local_vertices_;  // each vertex in its link's frame
  Triangles faces_;
  std::vector<int> vertex_link_;
  friend class BodyModelBuilder;
};

/// Per-vertex velocities (m/s) of a body between two poses `x0` and `x1` taken `dt` s apart.
Points body_velocity(const Points& x0, const Points& x1, double dt);

/// Closed triangle meshes of URDF primitives, centred at the origin (the link frame), metres.
TriMesh make_box(const Vec3& size);
TriMesh make_cylinder(double radius, double length, int segments);  ///< axis z
TriMesh make_sphere(double radius, int segments);

/// A body given directly as meshes of fixed topology (a skinned body from an upstream node or a
/// file sequence): frames at increasing times.
struct BodyMeshSequence {
  Triangles faces;
  std::vector<double> times;   ///< s, strictly increasing
  std::vector<Points> frames;  ///< one per time, each num_vertices x 3, m
  /// Loads files matching a printf-style pattern ("body_%04d.obj", frames 0,1,2,... until a file
  /// is missing) at `fps` frames per second. Throws MeshError / Error naming the bad file
  /// (unreadable, or a topology that differs from the first frame).
  static BodyMeshSequence from_files(const std::string& pattern, double fps,
                                     const struct MeshLoadOptions& options);
  /// Body positions at time t (s), linearly interpolated, clamped to the ends.
  void sample(double t, Points& out) const;
};

}  // namespace hood_cloth
