// Body-motion bags (sensor_msgs/JointState + /tf) and garment output bags, read and written with
// the rosbag C++ API (no roscore needed).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hood_cloth/body/motion.h"
#include "hood_cloth/core/types.h"

namespace hood_cloth {

/// Thrown for an unusable bag; what() names the bag and the reason.
class BagError : public Error {
 public:
  using Error::Error;
};

/// Reads a body motion: every sensor_msgs/JointState on `joint_topic` is a frame (its header
/// stamp is the frame time; stamps must increase), joint positions reordered to `joint_order`
/// (every name there must be in every message; extra names are ignored). The root pose is
/// world_frame -> root_frame from /tf, chained through intermediate frames if needed and
/// linearly interpolated at each joint stamp; with no /tf for it the root stays at `rest_root`.
/// Times are relative to the first frame, start_stamp absolute. Throws BagError.
JointMotion read_joint_motion_bag(const std::string& path, const std::string& joint_topic,
                                  const std::vector<std::string>& joint_order,
                                  const std::string& world_frame, const std::string& root_frame,
                                  const Isometry& rest_root);

/// Reads the world poses of `frames` from /tf in a bag, at the stamps of the transforms of the
/// first frame, the others interpolated. Throws BagError when a frame never appears.
FrameMotion read_frame_motion_bag(const std::string& path, const std::string& world_frame,
                                  const std::vector<std::string>& frames);

/// Writes a body-motion bag: JointState on `joint_topic` and world -> root on /tf, both
/// stamped start_stamp + times[i]. Throws BagError when the file cannot be written.
void write_joint_motion_bag(const std::string& path, const JointMotion& motion,
                            const std::string& joint_topic, const std::string& world_frame,
                            const std::string& root_frame);

/// Writes world -> frame transforms on /tf at each time. Throws BagError.
void write_frame_motion_bag(const std::string& path, const FrameMotion& motion,
                            const std::string& world_frame);

/// Writes garment states (hood_cloth/GarmentMesh on /hood_cloth/<garment>/mesh) into a
/// temporary file next to `path`, renamed to `path` by close(): an interrupted run never
/// leaves a partial file at `path` and keeps what was there before.
class GarmentBagWriter {
 public:
  /// Throws BagError when the folder is not writable.
  GarmentBagWriter(const std::string& path, const std::string& frame_id);
  ~GarmentBagWriter();  ///< without close(): the temporary file is removed
  GarmentBagWriter(const GarmentBagWriter&) = delete;
  GarmentBagWriter& operator=(const GarmentBagWriter&) = delete;

  /// One garment's state at `stamp` (s): positions (m), velocities (m/s), triangles.
  void write(double stamp, const std::string& garment, const Points& x, const Points& velocity,
             const Triangles& faces);
  /// Flushes and renames the temporary file to the final path. Throws BagError.
  void close();
  const std::string& path() const { return path_; }
  long messages() const { return messages_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_, tmp_path_, frame_id_;
  long messages_ = 0;
};

/// Reads back a garment bag: for each message, stamp, garment name and positions. For tests and
/// evaluation. Throws BagError.
struct GarmentBagFrame {
  double stamp = 0;
  std::string garment;
  Points vertices;
  Triangles faces;
};
std::vector<GarmentBagFrame> read_garment_bag(const std::string& path);

}  // namespace hood_cloth
