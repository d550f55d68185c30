#include "hood_cloth/mocap/posed_body.h"

#include <fmt/format.h>

#include <cmath>

namespace hood_cloth {
namespace {

// Body q from motion-ordered positions: by name, absent joints 0.
Eigen::VectorXd reorder(const BodyModel& body, const JointMotion& motion,
                        const Eigen::VectorXd& positions) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(body.joints().size()));
  for (size_t i = 0; i < motion.joint_names.size(); ++i) {
    const int j = body.joint_index(motion.joint_names[i]);
    if (j >= 0) q[j] = positions[static_cast<Eigen::Index>(i)];
  }
  return q;
}

TriMesh pose(const BodyModel& body, const Eigen::VectorXd& q, const Isometry& root) {
  TriMesh mesh;
  body.pose(q, root, mesh.vertices);
  mesh.faces = body.faces();
  return mesh;
}

}  // namespace

Eigen::VectorXd body_positions(const BodyModel& body, const JointMotion& motion, int frame) {
  motion.validate();
  if (frame < 0 || frame >= motion.num_frames()) {
    throw Error(fmt::format("joint motion '{}': frame {} out of range ({} frames)", motion.name,
                            frame, motion.num_frames()));
  }
  return reorder(body, motion, motion.positions[static_cast<size_t>(frame)]);
}

TriMesh posed_body(const BodyModel& body, const JointMotion& motion, int frame) {
  return pose(body, body_positions(body, motion, frame),
              motion.root_poses[static_cast<size_t>(frame)]);
}

TriMesh posed_body_at(const BodyModel& body, const JointMotion& motion, double t) {
  motion.validate();
  if (!std::isfinite(t)) {
    throw Error(fmt::format("joint motion '{}': time {} is not finite", motion.name, t));
  }
  Eigen::VectorXd positions;
  Isometry root;
  sample_motion(motion, t, positions, root);
  return pose(body, reorder(body, motion, positions), root);
}

}  // namespace hood_cloth
