// Posing a body for one frame of a body motion: what a renderer or an exporter needs to show the
// mannequin moving with a retargeted clip (or any JointMotion).
#pragma once

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/body/motion.h"
#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Joint positions for `body` (BodyModel::joints() order, rad or m) from frame `frame` of
/// `motion`, matched by joint name; body joints that the motion does not name stay 0. Throws
/// Error naming the motion when `frame` is out of range or the motion is inconsistent.
Eigen::VectorXd body_positions(const BodyModel& body, const JointMotion& motion, int frame);

/// The body posed at frame `frame` of `motion`: world vertices (m) and the body's triangles,
/// ready to render or to write with save_mesh(). Throws as body_positions().
TriMesh posed_body(const BodyModel& body, const JointMotion& motion, int frame);

/// The body posed at time `t` (s from the motion's start), interpolated between frames as
/// sample_motion() does and clamped to the ends. Throws Error for an empty or inconsistent
/// motion, or t not finite.
TriMesh posed_body_at(const BodyModel& body, const JointMotion& motion, double t);

}  // namespace hood_cloth
