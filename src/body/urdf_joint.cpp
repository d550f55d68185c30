#include "hood_cloth/body/urdf_joint.h"

#include <fmt/format.h>
#include <urdf_model/joint.h>
#include <urdf_model/pose.h>

#include <limits>

namespace hood_cloth {
namespace {

const char* joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FIXED:
      return "fixed";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    default:
      return "unknown";
  }
}

}  // namespace

Isometry urdf_pose_to_isometry(const urdf::Pose& pose) {
  Isometry t = Isometry::Identity();
  t.translation() = Vec3(pose.position.x, pose.position.y, pose.position.z);
  t.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  return t;
}

UrdfJoint read_urdf_joint(const urdf::Joint& joint, const std::string& source) {
  UrdfJoint out;
  out.origin = urdf_pose_to_isometry(joint.parent_to_joint_origin_transform);
  out.joint.name = joint.name;
  out.joint.type = joint_type_name(joint.type);
  if (joint.type == urdf::Joint::FIXED) return out;
  if (joint.type != urdf::Joint::REVOLUTE && joint.type != urdf::Joint::CONTINUOUS &&
      joint.type != urdf::Joint::PRISMATIC) {
    throw UrdfError(fmt::format(
        "{}: joint '{}' (parent '{}', child '{}') is {}: only fixed, revolute, continuous and "
        "prismatic joints are supported",
        source, joint.name, joint.parent_link_name, joint.child_link_name, out.joint.type));
  }
  const Vec3 axis(joint.axis.x, joint.axis.y, joint.axis.z);
  if (!axis.allFinite() || axis.norm() < 1e-12) {
    throw UrdfError(fmt::format("{}: joint '{}' has a zero or invalid axis ({} {} {})", source,
                                joint.name, axis.x(), axis.y(), axis.z()));
  }
  out.movable = true;
  out.axis = axis.normalized();
  out.prismatic = joint.type == urdf::Joint::PRISMATIC;
  if (joint.type == urdf::Joint::CONTINUOUS) {
    out.joint.lower = -std::numeric_limits<double>::infinity();
    out.joint.upper = std::numeric_limits<double>::infinity();
  } else if (joint.limits) {
    out.joint.lower = joint.limits->lower;
    out.joint.upper = joint.limits->upper;
  }
  if (joint.limits) out.joint.velocity_limit = joint.limits->velocity;
  return out;
}

}  // namespace hood_cloth
