// One URDF joint as hood_cloth reads it: the part BodyModel and KinematicTree share, so that the
// two agree on origins, axes, limits and which joints they refuse.
#pragma once

#include <string>

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/core/types.h"

namespace urdf {
class Joint;
class Pose;
}  // namespace urdf

namespace hood_cloth {

/// The rigid transform of a urdfdom pose (translation in m; the quaternion urdfdom builds from
/// rpy, normalised against round-off).
Isometry urdf_pose_to_isometry(const urdf::Pose& pose);

/// A joint between a link and its parent.
struct UrdfJoint {
  Isometry origin = Isometry::Identity();  ///< joint frame in the parent link frame
  bool movable = false;                    ///< false for a fixed joint
  Vec3 axis = Vec3::UnitX();               ///< unit axis in the joint frame (movable joints)
  bool prismatic = false;
  BodyJoint joint;  ///< name, type and limits (movable joints; the name always)
};

/// Reads `joint`. Throws UrdfError naming `source` (the URDF), the joint, its parent and child
/// links and the reason for a floating, planar or unknown joint type and for a zero or
/// non-finite axis of a movable joint.
UrdfJoint read_urdf_joint(const urdf::Joint& joint, const std::string& source);

}  // namespace hood_cloth
