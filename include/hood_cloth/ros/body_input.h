// Body input messages checked and converted for the simulation: sensor_msgs/JointState merged
// into a URDF body's joint vector, hood_cloth/BodyMesh into a posed body mesh. Bad parts of a
// message are reported (for a throttled log line) rather than thrown: a live node keeps serving.
#pragma once

#include <hood_cloth/BodyMesh.h>
#include <sensor_msgs/JointState.h>

#include <string>
#include <vector>

#include "hood_cloth/body/body_model.h"

namespace hood_cloth {

/// The outcome of reading one input message.
struct InputCheck {
  bool usable = true;   ///< false: drop the message (nothing in it was used)
  std::string problem;  ///< what was wrong or ignored, naming joints/indices; "" when nothing
};

/// Joint positions of a URDF body assembled from JointState messages, which may each carry only
/// some joints (as several publishers on /joint_states do): each joint keeps its last value.
class JointStateMerger {
 public:
  /// `body` must outlive the merger. All joints start at 0 (the rest pose), as not yet given.
  explicit JointStateMerger(const BodyModel& body);

  /// Merges `msg`: names the body does not have and non-finite positions are ignored (that
  /// joint keeps its value) and reported; continuous joints are unwrapped to within pi of their
  /// previous value, so interpolation between frames takes the short way round. A message whose
  /// name and position arrays differ in length is unusable and changes nothing. Joints not given
  /// by any message so far are reported, named.
  InputCheck merge(const sensor_msgs::JointState& msg);

  /// Current joint positions (rad or m), in body.joints() order.
  const Eigen::VectorXd& positions() const { return q_; }
  /// Forgets the history (all joints back to 0, none given).
  void clear();

 private:
  const BodyModel& body_;
  Eigen::VectorXd q_;
  std::vector<char> given_;
  std::vector<char> continuous_;
};

/// Reads a BodyMesh into `x` (N x 3, m, in msg.header.frame_id) and `faces`. `faces` holds the
/// topology so far (empty before the first message); a message with no triangles keeps it, one
/// with triangles must repeat it when there is one (a fixed-topology stream). Unusable, with
/// `x` and `faces` unchanged, when: the triangle array's length is not a multiple of 3, an
/// index is out of range (named), there is no topology yet, the vertex count differs from
/// `expected_vertices` (when > 0) or is too small for the topology so far, the topology changes,
/// or a vertex is not finite (named).
InputCheck read_body_mesh(const BodyMesh& msg, int expected_vertices, Points& x, Triangles& faces);

}  // namespace hood_cloth
