// Body self-contact after retargeting: a captured subject whose hands touch its own hips and
// thighs, retargeted onto a body of other proportions (the mannequin's hips are wider), puts
// the hands inside the body, and no cloth between them can stay outside both. keep_links_clear()
// turns one joint per rule (an arm's shoulder abduction) by the least angle that keeps the rule's
// links `margin` outside its obstacle links, smoothed over time so the correction adds no jerk.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "hood_cloth/body/body_model.h"
#include "hood_cloth/body/motion.h"

namespace hood_cloth {

/// One clearance rule: turning `joint` (in `direction`, +1 or -1) moves `links` away from
/// `obstacles` (e.g. left_shoulder_abduction; left_forearm, left_hand; pelvis, left_thigh).
struct ClearanceRule {
  std::string joint;
  double direction = 1.0;
  std::vector<std::string> links, obstacles;
  int line = 0;  ///< in the map file, for messages
  /// m: vertices of `links` closer than this to their own link's origin (the joint the link
  /// hangs from) are not tested: an upper arm always meets the chest at the shoulder, and only
  /// its length below the armpit can be kept clear. >= 0.
  double ignore_within = 0.0;
  /// m: this rule's margin; NaN takes ClearanceConfig::margin.
  double margin = std::numeric_limits<double>::quiet_NaN();
};

/// The map's `clearance` section; no rules: nothing is changed.
struct ClearanceConfig {
  double margin = 0.01;     ///< m, least signed distance of the links' vertices to the obstacles
  double smoothing = 0.25;  ///< s, half-width of the temporal smoothing of the correction (>= 0)
  double max_angle = 1.0;   ///< rad, largest correction tried per frame (> 0)
  std::vector<ClearanceRule> rules;
};

/// Per rule: what keep_links_clear() found and did.
struct ClearanceStats {
  std::string joint;
  int frames_corrected = 0;         ///< frames whose joint was turned (after smoothing)
  double max_correction = 0;        ///< rad
  double min_clearance_before = 0;  ///< m, over frames: least signed distance before
  double min_clearance_after = 0;   ///< m, after (below margin where the joint could not reach it)
};

/// Least signed distance (m; negative: inside) of the vertices of the links `links` (those at
/// least `ignore_within` m from their link's origin) to the closed meshes of the links
/// `obstacles`, with the body posed at joint positions `q` (body joint order) and root pose
/// `root`. The sign comes from the nearest obstacle face's normal. Throws Error naming a link
/// that is unknown or has no mesh, or when `ignore_within` leaves no vertex to test.
double link_clearance(const BodyModel& body, const std::vector<std::string>& links,
                      const std::vector<std::string>& obstacles, const Eigen::VectorXd& q,
                      const Isometry& root, double ignore_within = 0.0);

/// Applies `config` to every frame of `motion` (in place; joints matched by name): per frame
/// and rule the least correction c >= 0 (rad, to within 1 mrad, at most max_angle and the joint's
/// limit) with link_clearance(q + direction c) >= margin (where none reaches it, the one of the
/// 0.05 rad search steps with the largest clearance if that closes half the shortfall, else 0),
/// then c is smoothed over time (running
/// maximum then moving average over +-smoothing s, so it never drops below a frame's own need)
/// and added. Rules apply in order, each to the motion the ones before it corrected. Returns one
/// ClearanceStats per rule. Throws Error naming the rule's line and the joint or link that the
/// body or the motion lacks, and for a config that does not validate (margin not finite,
/// smoothing < 0, max_angle <= 0, direction not +-1, empty links or obstacles, a rule's
/// ignore_within < 0 or leaving no vertex, a rule's margin infinite).
std::vector<ClearanceStats> keep_links_clear(const BodyModel& body, const ClearanceConfig& config,
                                             JointMotion& motion);

}  // namespace hood_cloth
