#include "hood_cloth/mocap/kinematic_tree.h"

#include <fmt/format.h>
#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <sstream>

#include "hood_cloth/body/urdf_joint.h"

namespace hood_cloth {

KinematicTree KinematicTree::from_urdf_string(const std::string& xml, const std::string& name) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) {
    // BodyModel's parser captures urdfdom's reasons (and XML positions) for its message; it
    // fails in the same place, before it would look at any mesh.
    BodyModel::from_urdf_string(xml, "", name);
    throw UrdfError(fmt::format("{}: urdfdom cannot parse the URDF", name));
  }
  const urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) throw UrdfError(fmt::format("{}: no root link", name));
  KinematicTree tree;
  tree.name_ = model->getName();
  tree.add_link(*root, -1, name);
  return tree;
}

void KinematicTree::add_link(const urdf::Link& link, int parent, const std::string& name) {
  Link entry;
  entry.name = link.name;
  entry.parent = parent;
  if (parent >= 0) {
    const UrdfJoint read = read_urdf_joint(*link.parent_joint, name);
    entry.joint_name = read.joint.name;
    entry.origin = read.origin;
    if (read.movable) {
      entry.axis = read.axis;
      entry.prismatic = read.prismatic;
      entry.joint = static_cast<int>(joints_.size());
      joints_.push_back(read.joint);
      joint_links_.push_back(static_cast<int>(links_.size()));
    }
  }
  const int index = static_cast<int>(links_.size());
  links_.push_back(entry);
  // Depth-first, children in URDF order, as BodyModel visits them.
  for (const urdf::LinkSharedPtr& child : link.child_links) add_link(*child, index, name);
}

KinematicTree KinematicTree::from_urdf_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UrdfError(fmt::format("{}: cannot open the URDF file", path));
  std::ostringstream xml;
  xml << in.rdbuf();
  if (in.bad()) throw UrdfError(fmt::format("{}: cannot read the URDF file", path));
  return from_urdf_string(xml.str(), path);
}

int KinematicTree::link_index(const std::string& link) const {
  for (size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == link) return static_cast<int>(i);
  }
  return -1;
}

int KinematicTree::joint_index(const std::string& joint) const {
  for (size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == joint) return static_cast<int>(i);
  }
  return -1;
}

std::vector<std::string> KinematicTree::joint_names() const {
  std::vector<std::string> names;
  names.reserve(joints_.size());
  for (const BodyJoint& j : joints_) names.push_back(j.name);
  return names;
}

void KinematicTree::link_poses(const Eigen::VectorXd& q, const Isometry& root,
                               std::vector<Isometry>& out) const {
  if (q.size() != static_cast<Eigen::Index>(joints_.size())) {
    throw Error(fmt::format("kinematic tree '{}': {} joint positions for {} joints", name_,
                            q.size(), joints_.size()));
  }
  if (out.size() != links_.size()) out.resize(links_.size());
  for (size_t i = 0; i < links_.size(); ++i) {
    const Link& l = links_[i];
    if (l.parent < 0) {
      out[i] = root;
      continue;
    }
    Isometry t = out[static_cast<size_t>(l.parent)] * l.origin;
    if (l.joint >= 0) {
      const double v = q[l.joint];
      if (l.prismatic) {
        t.translate(l.axis * v);
      } else {
        t.rotate(Eigen::AngleAxisd(v, l.axis));
      }
    }
    out[i] = t;
  }
}

}  // namespace hood_cloth
