// Retargeting BVH motion capture onto a URDF body (e.g. the mannequin): a mapping from BVH
// joints to URDF links (YAML), rest-pose alignment from bone directions, a least-squares fit of
// each BVH bone rotation onto the URDF joint axes within limits, the root as world -> root link,
// Y-up to Z-up, and resampling to the scene's rate with a Lanczos filter.
//
// Method, per capture frame:
//  1. BVH world rotations G_b of the mapped BVH joints (bvh.h conventions), converted to the
//     body's axes (REP-103: x forward, y left, z up) by the map's `axes`.
//  2. Rest-pose alignment, once per bone: the BVH rest pose (all channels zero) and the URDF rest
//     pose (q = 0, root link unrotated) may differ (a T-pose or legs apart vs the mannequin's
//     30 degree A-pose). The alignment S_b is a world rotation taking the BVH bone's rest
//     direction (joint -> `bvh_tip`) to the link's rest direction (link -> `link_tip`, or
//     `link_direction`). The twist about the bone comes from, in this order of preference:
//     a `lateral` pair of rest vectors (e.g. the hip line) matched too; a `hinge`: the
//     principal rotation axis of a BVH joint over the clip (e.g. the elbow's) matched to the
//     axis of the URDF joint it drives (both with these two, primary direction exact and the
//     second projected: the TRIAD method); else the parent bone's alignment followed by the
//     shortest arc, so a bone keeps its parent's twist (and a foot stays flat on a shin whose
//     rest direction was corrected). The link's target world rotation is then
//     W_k = G_b * S_b^T * L_k with L_k its rest world rotation, so a BVH pose whose bones point
//     like the URDF's rest bones gives q = 0.
//  3. Joint angles, in topological order: the links between a mapped link and its nearest mapped
//     ancestor form a chain of URDF joints (a 3-axis shoulder, a 1-axis knee). Given the
//     ancestor's achieved rotation, the chain's angles minimise the geodesic distance to W_k
//     (its twist about the bone weighted by `twist_weight`) by Gauss-Newton with a
//     box-constrained active set (angles stay within the limits: a joint with fewer degrees of
//     freedom takes the best fit of the BVH rotation), warm-started from the previous frame so
//     Euler branches stay continuous. BVH joints that are not mapped (a
//     collar, a toe) fold into the world rotation of the next mapped one; URDF joints on no
//     chain stay at 0.
//  4. Root: world -> root link rotation W_root (as in 2) and translation = scale * the mapped
//     BVH root joint's position, where scale is the ratio of the URDF's and the BVH's leg
//     lengths (`scale_reference`), or 1.
// Over the selected window: `align_start` turns the clip about z and shifts it horizontally so
// the root starts above the world origin facing +x, and the floor offset (`floor: auto`) lifts
// the root so that the median over frames of the lowest sole point is at z = 0. The frames are
// then resampled to the output rate (lanczos_resample) and clamped to the limits again. A
// lead-in (RetargetOptions::lead_in, 1 s by default) eases from the rest pose (q = 0, the map's
// rest_root) to the first frame with a smootherstep, zero velocity and acceleration at both
// ends, because simulations start with the garments at rest on the rest pose. Retargeting is
// kinematic: no foot-skate cleanup; body self-contact is removed afterwards where the map's
// `clearance` asks for it (keep_links_clear(), clearance.h), with the body's meshes.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "hood_cloth/body/motion.h"
#include "hood_cloth/core/types.h"
#include "hood_cloth/mocap/bvh.h"
#include "hood_cloth/mocap/clearance.h"
#include "hood_cloth/mocap/kinematic_tree.h"

namespace hood_cloth {

/// Thrown for an unusable retargeting map, or a map that does not fit the BVH skeleton or the
/// URDF; what() names the map file (and line), the joint or link, and the reason.
class RetargetError : public Error {
 public:
  using Error::Error;
};

/// One BVH bone driving one URDF link.
struct RetargetBone {
  std::string link;      ///< URDF link whose world rotation follows the BVH bone
  std::string bvh;       ///< BVH joint whose world rotation drives it
  std::string bvh_tip;   ///< BVH joint or end site ("<joint>_End"): rest direction bvh -> tip
  std::string link_tip;  ///< URDF link: rest direction link -> link_tip (or link_direction)
  Vec3 link_direction = Vec3::Zero();  ///< rest direction in the link frame, when no link_tip
  /// Optional twist reference: the rest vectors BVH joint [0] -> [1] and URDF link [0] -> [1]
  /// (e.g. right hip -> left hip) are matched too. Both empty or both set.
  std::vector<std::string> bvh_lateral, link_lateral;
  /// Optional twist reference (instead of lateral): a BVH joint that is mapped as a bone whose
  /// chain is one URDF joint (e.g. the elbow); its principal rotation axis over the clip, and
  /// the URDF joint's axis, are matched too. Each axis is signed so that the usual bending is
  /// positive (the BVH joint's mean angle about it; the URDF joint's range midpoint).
  std::string hinge;
  /// Weight (0..1) of the twist about the bone against its direction in the fit: below 1 for a
  /// link whose twist the URDF cannot follow (a hand without forearm rotation), so that the fit
  /// points it the right way instead of splitting the difference.
  double twist_weight = 1.0;
  int line = 0;  ///< in the map file, for messages
};

/// A point of a foot in its link's frame (m), used to find the floor.
struct SolePoint {
  std::string link;
  Vec3 point = Vec3::Zero();
};

/// How a BVH skeleton maps onto a URDF body (config/retarget/*.yaml; see mannequin_cmu.yaml).
struct RetargetMap {
  std::string source;      ///< file name, for messages
  double bvh_units = 1.0;  ///< metres per BVH length unit
  /// Rotation taking BVH axes to the body's (REP-103) axes, from the map's
  /// `axes: {forward: z, left: x, up: y}` (which BVH axis points forward, left, up; "-x" etc.).
  Mat3 bvh_to_body = Mat3::Identity();
  RetargetBone root;  ///< link = the URDF root link
  std::vector<RetargetBone> bones;
  /// Root translation scale: URDF path length root link -> scale_link over BVH path length
  /// root joint -> scale_bvh (e.g. the left ankle / foot). Both empty: root_scale.
  std::string scale_bvh, scale_link;
  double root_scale = 1.0;
  bool floor_auto = true;   ///< lift to put the median lowest sole point on z = 0
  double floor_offset = 0;  ///< m added to the root height (after floor_auto, if set)
  std::vector<SolePoint> sole_points;
  bool align_start = true;                    ///< start above the origin facing +x
  Isometry rest_root = Isometry::Identity();  ///< the body's rest root pose, for the lead-in
  /// Narrower joint ranges for retargeting (rad or m), intersected with the URDF limits: e.g.
  /// to keep the arms clear of a wider body than the captured one.
  std::map<std::string, std::pair<double, double>> limits;
  /// Body self-contact to remove after retargeting (the map's `clearance`; see clearance.h).
  /// Retargeter::retarget() does not apply it (it has no meshes): keep_links_clear() does.
  ClearanceConfig clearance;

  /// Parses a map file. Throws RetargetError naming the file and line on YAML errors, missing
  /// or mistyped keys, unknown axes or an improper axis permutation.
  static RetargetMap from_yaml_file(const std::string& path);
  /// Parses map YAML; `source` names it in messages. Throws as from_yaml_file().
  static RetargetMap from_yaml_string(const std::string& yaml, const std::string& source);
};

/// What to produce from a clip.
struct RetargetOptions {
  double rate_hz = 30.0;  ///< output rate (Hz, > 0)
  double start = 0.0;     ///< s into the clip where the output starts (>= 0)
  double duration = std::numeric_limits<double>::infinity();  ///< s, cut at the clip's end
  /// s of easing from the map's rest_root and q = 0 to the first frame (0: none): simulations
  /// start with garments at rest. Rounded up to whole output frames.
  double lead_in = 1.0;
  double start_stamp = 1.0;  ///< JointMotion::start_stamp (ROS time of t = 0)
};

/// Figures about one retargeting run, for reports and tests.
struct RetargetStats {
  int capture_frames = 0;  ///< BVH frames solved (the window plus the filter's margin)
  int output_frames = 0;
  int lead_in_frames = 0;
  double root_scale = 1.0;
  double floor_lift = 0;  ///< m added to the root height (floor_auto and floor_offset)
  std::vector<std::string> unmapped_joints;  ///< URDF joints on no chain (held at 0)
  /// Per mapped bone (root first): orientation misfit (rad, geodesic) between the link's
  /// achieved and target world rotations, and direction misfit (rad, angle between the
  /// achieved and target bone directions), over the capture frames solved.
  std::vector<std::string> bone_links;
  std::vector<double> bone_mean_misfit, bone_max_misfit;
  std::vector<double> bone_mean_direction_misfit, bone_max_direction_misfit;
  /// Per URDF joint (q order): fraction of solved capture frames held at a limit, the largest
  /// speed (rad/s or m/s) between output frames (lead-in included), and the time (s, motion
  /// time) of the frame that speed ends at.
  std::vector<double> at_limit_fraction, max_speed, max_speed_time;
  /// Lowest sole point (m, world z) per output frame after the lead-in: min and max over frames.
  double sole_min = 0, sole_max = 0;
};

/// Called with (frames solved, frames to solve) while retargeting.
using RetargetProgress = std::function<void(int, int)>;

/// Retargets clips of one BVH skeleton onto one URDF body with one map. Immutable after
/// construction; the per-bone alignments are computed once.
class Retargeter {
 public:
  /// Checks the map against the skeleton of `skeleton` and the body, and computes the
  /// alignments (a `hinge` axis from the frames of `skeleton`). Throws RetargetError naming the
  /// map and the BVH joint or URDF link that is missing, mapped twice, not the root where it
  /// must be, gives a zero rest direction, or a hinge that does not rotate or drives a chain of
  /// more than one joint.
  Retargeter(const BvhClip& skeleton, const KinematicTree& body, RetargetMap map);

  const KinematicTree& body() const { return body_; }
  const RetargetMap& map() const { return map_; }
  /// The root translation scale in use (scale_reference or root_scale).
  double root_scale() const { return root_scale_; }

  /// Step 1-4 of the header comment for one capture frame: joint positions `q` (in: the warm
  /// start, e.g. the previous frame's or zeros; out: the fit) and the root pose before the
  /// start alignment and floor offset. `misfit` and `direction_misfit`, if given, receive one
  /// angle (rad) per mapped bone (as RetargetStats). Throws RetargetError when `clip` has a
  /// different skeleton, BvhError for a bad frame.
  void solve_frame(const BvhClip& clip, int frame, Eigen::VectorXd& q, Isometry& root,
                   std::vector<double>* misfit = nullptr,
                   std::vector<double>* direction_misfit = nullptr) const;

  /// The whole pipeline: the body motion at options.rate_hz over [start, start + duration] of
  /// the clip (times from 0, the lead-in first), joint_names = the body's joints. Throws
  /// RetargetError for bad options (a rate or lead-in that is not finite and >= 0 / > 0, a
  /// start past the clip's end) or a clip of another skeleton.
  JointMotion retarget(const BvhClip& clip, const RetargetOptions& options,
                       RetargetStats* stats = nullptr, const RetargetProgress& progress = {}) const;

 private:
  struct Bone {
    int spec = 0;                    // 0: map_.root, i > 0: map_.bones[i - 1]
    int link = -1;                   // URDF link index
    int bvh = -1;                    // BVH joint index
    Mat3 align = Mat3::Identity();   // S_b^T * L_k: W_k = G_b * align
    Vec3 direction = Vec3::UnitZ();  // unit rest bone direction in the link frame
    double twist_weight = 1.0;
    int parent_bone = -1;    // bone of the nearest mapped ancestor link (-1 for the root)
    std::vector<int> chain;  // links from below the ancestor down to `link`, top first
  };
  Vec3 hinge_axis(const BvhClip& skeleton, int joint, int line) const;
  Vec3 urdf_hinge_axis(int bvh_joint, const std::string& name,
                       const std::vector<Isometry>& urdf_rest, int line) const;
  std::vector<double> sole_heights(const std::vector<Eigen::VectorXd>& q,
                                   const std::vector<Isometry>& roots) const;

  KinematicTree body_;
  RetargetMap map_;
  std::string skeleton_source_;
  std::vector<std::string> skeleton_names_;  // to check clips against the skeleton
  std::vector<Bone> bones_;                  // root first, then topological order of links
  Eigen::VectorXd lower_, upper_;            // effective limits per joint
  double root_scale_ = 1.0;
  std::vector<std::pair<int, Vec3>> soles_;  // link index, point
};

/// Resamples a uniformly sampled signal (samples[i] at time i / in_rate, all of one size) at
/// `times` (s) with a Lanczos-3 kernel whose width follows the coarser of the two rates:
/// h(t) = sinc(t / T) sinc(t / 3T), T = max(1 / out_rate, 1 / in_rate), normalised by the sum
/// of the weights. Downsampling 120 -> 30 Hz this low-passes before decimating (the continuous
/// kernel's response is flat to 10 Hz, 0.5 at the 15 Hz Nyquist rate, 0 above 20 Hz: human
/// motion passes, marker jitter does not alias); at T = 1 / in_rate it interpolates through the
/// samples. Near the ends the signal is continued by point reflection about the end sample,
/// which keeps its slope (times should lie within the samples' span, or close to it). Throws
/// Error on empty input, mismatched sizes, rates that are not finite and > 0, or a time that is
/// not finite.
std::vector<Eigen::VectorXd> lanczos_resample(const std::vector<Eigen::VectorXd>& samples,
                                              double in_rate, double out_rate,
                                              const std::vector<double>& times);

}  // namespace hood_cloth
