// Biovision Hierarchy (BVH) motion capture files: the skeleton (hierarchy, offsets, channels, end
// sites) and the per-frame channel values, read by a small dedicated parser.
//
// Why not assimp's BVH importer: it reads values as single-precision floats, turns each joint's
// channels into quaternion keys (the Euler channel order is gone), does not check that every
// frame line holds one value per channel or that the frame count matches "Frames:", and reports
// the line only for some errors. BVH is a simple format; this parser keeps the file's values
// exactly and names the file and line of every error.
//
// Conventions (those of the Biovision format and of the tools that write it): a joint's local
// transform is a translation by OFFSET plus its position channels, then the rotation channels
// composed in the order listed: "CHANNELS 3 Zrotation Yrotation Xrotation" is
// R = Rz(z) * Ry(y) * Rx(x) acting on column vectors, angles in degrees. A joint's world
// transform is its parent's times its local one. Lengths are in the file's units and axes are
// the file's (often Y up); retarget.h converts them.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for a BVH file that cannot be used; what() is "<file>:<line>: <reason>" where a line
/// applies, else "<file>: <reason>".
class BvhError : public Error {
 public:
  using Error::Error;
};

/// One channel of a BVH joint: a translation along or a rotation about a file axis.
enum class BvhChannel : std::uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation
};

/// The channel's name as BVH writes it ("Xposition", ..., "Zrotation").
const char* bvh_channel_name(BvhChannel channel);

/// One node of the hierarchy: a ROOT, a JOINT, or an End Site (no channels).
struct BvhJoint {
  std::string name;                  ///< unique; an End Site is called "<parent name>_End"
  int parent = -1;                   ///< index into BvhClip::joints, -1 for the root
  Vec3 offset = Vec3::Zero();        ///< from the parent joint, file units, parent frame
  std::vector<BvhChannel> channels;  ///< in the file's order
  int first_channel = 0;  ///< column of channels[0] in BvhClip::values (if it has channels)
  bool end_site = false;
  int line = 0;  ///< line of the ROOT / JOINT / End Site keyword (1-based), for messages
};

/// A BVH file: one skeleton and its motion.
struct BvhClip {
  std::string source;            ///< file name (or the name given to parse_bvh), for messages
  std::vector<BvhJoint> joints;  ///< in file order: the root first, parents before children
  double frame_time = 0;         ///< s between frames (> 0)
  /// num_frames x num_channels channel values as in the file: file units and degrees, columns
  /// in the order the joints (then their channels) are declared.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> values;

  int num_frames() const { return static_cast<int>(values.rows()); }
  int num_channels() const { return static_cast<int>(values.cols()); }
  /// Capture rate, 1 / frame_time (Hz).
  double rate_hz() const { return 1.0 / frame_time; }
  /// Index of the joint (or end site) called `name`, or -1.
  int joint_index(const std::string& name) const;
  /// Local transform of joint `joint` at frame `frame` (file units), as the header comment
  /// describes; frame -1 is the rest pose (all channels zero). Throws BvhError naming the file
  /// for an index out of range.
  Isometry local_transform(int joint, int frame) const;
  /// World transforms of every joint at `frame` (-1: rest pose), in `joints` order; `out` is
  /// resized only when its size differs. Throws as local_transform().
  void world_transforms(int frame, std::vector<Isometry>& out) const;
};

/// Reads a BVH file. Throws BvhError naming the file (and line) when it cannot be read, for
/// syntax errors (a missing HIERARCHY / ROOT / MOTION / OFFSET / CHANNELS / brace, unknown
/// keywords or channel names, a CHANNELS count that does not match its names, a truncated
/// hierarchy, duplicate joint names), non-numeric or non-finite numbers, a frame line whose
/// value count is not the channel count, more or fewer frame lines than "Frames:" says, and a
/// frame time that is not > 0.
BvhClip read_bvh(const std::string& path);

/// Parses BVH text; `source` names it in error messages. Throws as read_bvh().
BvhClip parse_bvh(std::string_view text, const std::string& source);

}  // namespace hood_cloth
