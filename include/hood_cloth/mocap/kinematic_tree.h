// The kinematic tree of a URDF body without its geometry: links, joint origins and axes, limits,
// forward kinematics. Retargeting needs the joint axes and the parent of every link, which
// BodyModel keeps private; this reads them with urdfdom and never loads a mesh.
#pragma once

#include <string>
#include <vector>

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/core/types.h"

namespace urdf {
class Link;
}

namespace hood_cloth {

/// An immutable tree of links joined by fixed, revolute, continuous or prismatic joints, in the
/// same order as BodyModel (depth-first from the root, children in URDF order), so q vectors are
/// interchangeable with a BodyModel of the same URDF.
class KinematicTree {
 public:
  /// One link and the joint from its parent.
  struct Link {
    std::string name;
    int parent = -1;                         ///< link index, -1 for the root
    int joint = -1;                          ///< movable joint index (into q), -1: fixed / root
    std::string joint_name;                  ///< joint from the parent ("" for the root)
    Isometry origin = Isometry::Identity();  ///< joint frame in the parent link frame
    Vec3 axis = Vec3::UnitX();               ///< unit joint axis in the joint frame
    bool prismatic = false;
  };

  /// Parses URDF XML; `name` is used in error messages. Throws UrdfError naming `name` and the
  /// reason (XML or URDF errors, floating or planar joints, a zero axis).
  static KinematicTree from_urdf_string(const std::string& xml, const std::string& name);
  /// Reads and parses a URDF file. Throws UrdfError naming `path`.
  static KinematicTree from_urdf_file(const std::string& path);

  /// The robot name given in the URDF.
  const std::string& name() const { return name_; }
  /// Links in depth-first order, root first.
  const std::vector<Link>& links() const { return links_; }
  /// Movable joints in the order of their child links (as BodyModel::joints()).
  const std::vector<BodyJoint>& joints() const { return joints_; }
  /// Index of the link moved by movable joint `joint`.
  int joint_link(int joint) const { return joint_links_.at(static_cast<size_t>(joint)); }
  /// Index of the link called `name`, or -1.
  int link_index(const std::string& name) const;
  /// Index of the movable joint called `name`, or -1.
  int joint_index(const std::string& name) const;
  /// Movable joint names in q order.
  std::vector<std::string> joint_names() const;

  /// World poses of all links for joint positions q (rad or m, joints() order) and the root
  /// link's world pose: child = parent * origin * motion(q) as in BodyModel::link_poses(). `out`
  /// is resized only when its size differs. Throws Error when q has the wrong size.
  void link_poses(const Eigen::VectorXd& q, const Isometry& root, std::vector<Isometry>& out) const;

 private:
  void add_link(const urdf::Link& link, int parent, const std::string& name);

  std::string name_;
  std::vector<Link> links_;
  std::vector<BodyJoint> joints_;
  std::vector<int> joint_links_;
};

}  // namespace hood_cloth
