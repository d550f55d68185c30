// Articulated bodies from URDF: link meshes, joints, forward kinematics, the posed body mesh.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hood_cloth/core/types.h"
#include "hood_cloth/mesh/mesh.h"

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
  std::string type;             ///< "revolute", "continuous" or "prismatic"
  double lower = 0, upper = 0;  ///< limits (rad or m); continuous: -inf..inf
  double velocity_limit = 0;    ///< rad/s or m/s, 0 when the URDF gives none
};

/// An immutable articulated body: a tree of links, each with a triangle mesh in its own frame,
/// and the joints between them. Pose it with pose(). Safe to share between threads. A
/// default-constructed BodyModel is empty (no links: root_link() must not be called).
class BodyModel {
 public:
  /// Parses a URDF file. Relative and file:// mesh paths resolve against the file's folder.
  /// Throws UrdfError naming `path` and the link/joint/file on: an unreadable file, XML/URDF
  /// errors, floating or planar joints, a zero joint axis, unresolvable mesh URIs, missing or
  /// invalid meshes (MeshError reasons are included), bad primitive sizes. Links without
  /// geometry are fine. <mimic> is ignored: a mimic joint is an ordinary movable joint whose
  /// value comes with q (as joint_state_publisher publishes it).
  static BodyModel from_urdf_file(const std::string& path, const BodyLoadOptions& options = {});
  /// Parses URDF XML (e.g. robot_description); `base_dir` resolves relative mesh paths (empty:
  /// the working directory), `name` is used in error messages. Throws as from_urdf_file().
  static BodyModel from_urdf_string(const std::string& xml, const std::string& base_dir,
                                    const std::string& name, const BodyLoadOptions& options = {});

  /// The robot name given in the URDF.
  const std::string& name() const { return name_; }
  /// Name of the root link (the frame that link_poses() places at `root`).
  const std::string& root_link() const { return link_names_.front(); }
  /// Link names in topological order (parents before children, root first).
  const std::vector<std::string>& link_names() const { return link_names_; }
  /// Movable joints, in topological order of their child links; q is indexed alike.
  const std::vector<BodyJoint>& joints() const { return joints_; }
  /// Index of the movable joint called `name`, or -1 (also for fixed joints).
  int joint_index(const std::string& name) const;
  /// Index of the link called `name` into link_names() / link_poses(), or -1.
  int link_index(const std::string& name) const;

  /// Link frames in the world for joint positions `q` (one per joints(), rad or m; values are
  /// used as given, not clamped) and the root link's pose `root` in the world: child = parent *
  /// joint origin * motion(q) with motion a rotation about the unit joint axis (revolute,
  /// continuous) or a translation along it (prismatic). Returns one transform per link_names().
  /// Throws Error when q has the wrong size or non-finite values, or `root` is not finite.
  std::vector<Isometry> link_poses(const Eigen::VectorXd& q, const Isometry& root) const;
  /// As above, writing into `out` (resized only when its size differs, so no allocation in a
  /// loop).
  void link_poses(const Eigen::VectorXd& q, const Isometry& root, std::vector<Isometry>& out) const;

  /// The posed body as one mesh: writes num_vertices() x 3 world positions (m) into `out`
  /// (resized only when its size differs). Allocation-free after the first call on a thread
  /// (link frames go to a per-thread scratch buffer). Throws as link_poses().
  void pose(const Eigen::VectorXd& q, const Isometry& root, Points& out) const;

  /// Rest-frame mesh data of the merged body: triangles and the link index of each vertex.
  /// Vertices are grouped by link, in link order.
  const Triangles& faces() const { return faces_; }
  const std::vector<int>& vertex_link() const { return vertex_link_; }
  /// Vertex positions in their own link's frame (m), num_vertices() x 3.
  const Points& local_vertices() const { return local_vertices_; }
  /// Vertices of the merged body mesh (rows of pose()'s output).
  int num_vertices() const { return static_cast<int>(local_vertices_.rows()); }

 private:
  struct Link {
    int parent = -1;  // parent link index, -1 for the root
    int joint = -1;   // movable joint index, -1 for fixed joints and the root
    Isometry origin = Isometry::Identity();  // joint origin in the parent frame
    Vec3 axis = Vec3::UnitX();               // unit joint axis in the joint frame
    bool prismatic = false;
  };
  void check_inputs(const Eigen::VectorXd& q, const Isometry& root) const;

  std::string name_;
  std::vector<std::string> link_names_;  // topological order: parents before children
  std::vector<Link> links_;
  std::vector<BodyJoint> joints_;
  Points local_vertices_;  // each vertex in its link's frame
  Triangles faces_;
  std::vector<int> vertex_link_;
  std::vector<int> link_vertex_begin_;  // link i owns vertices [begin[i], begin[i+1])
  friend class BodyModelBuilder;
};

/// Per-vertex velocities (m/s) of a body between two poses `x0` and `x1` (N x 3, m) taken `dt`
/// s apart: (x1 - x0) / dt. Throws Error when the shapes differ or dt is not finite and > 0.
Points body_velocity(const Points& x0, const Points& x1, double dt);

/// Closed, outward-oriented (counter-clockwise seen from outside) triangle meshes of URDF
/// primitives, centred at the origin (the link frame), metres. Vertices lie on the exact
/// surface, so curved primitives are slightly inscribed. Throw Error on sizes that are not
/// finite and > 0, or fewer than 3 segments.
/// Box of edge lengths size (x, y, z): 8 vertices, 12 triangles.
TriMesh make_box(const Vec3& size);
/// Cylinder along z from -length/2 to length/2: `segments` sides, fan-triangulated caps.
TriMesh make_cylinder(double radius, double length, int segments);
/// UV sphere: `segments` meridians, max(2, segments / 2) latitude bands, one vertex per pole.
TriMesh make_sphere(double radius, int segments);

/// A body given directly as meshes of fixed topology (a skinned body from an upstream node or a
/// file sequence): frames at increasing times.
struct BodyMeshSequence {
  Triangles faces;
  std::vector<double> times;   ///< s, strictly increasing
  std::vector<Points> frames;  ///< one per time, each num_vertices x 3, m
  /// Loads files matching a printf-style pattern with one integer conversion
  /// ("body_%04d.obj"): frames 0, 1, 2, ... (or 1, 2, ... when there is no frame 0) until a file
  /// is missing, at `fps` frames per second, the first at t = 0. Throws MeshError / Error naming
  /// the bad file (unreadable, or a topology that differs from the first frame) or the pattern
  /// (no frame number in it, no file for frame 0 or 1), or on fps not finite and > 0. Welding
  /// and repairs in `options` must act alike on every frame; validate = false keeps the files'
  /// own vertex order untouched.
  static BodyMeshSequence from_files(const std::string& pattern, double fps,
                                     const MeshLoadOptions& options = {});
  /// Body positions (m) at time t (s), linearly interpolated, clamped to the ends; `out` is
  /// resized only when its size differs. Throws Error when the sequence is empty or
  /// inconsistent (times/frames sizes) or t is NaN.
  void sample(double t, Points& out) const;
};

}  // namespace hood_cloth
