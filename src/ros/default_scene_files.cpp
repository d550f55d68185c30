#include "hood_cloth/ros/default_scene_files.h"

#include <fmt/format.h>

#include <filesystem>

#include "hood_cloth/assets/default_scene.h"
#include "hood_cloth/ros/bag_io.h"

namespace hood_cloth {
namespace fs = std::filesystem;

void write_default_scene_files(const std::string& data_dir) {
  assets::write_default_scene(data_dir);
  fmt::print("wrote {}/mannequin and {}/garments\n", data_dir, data_dir);
  const auto mannequin = assets::make_mannequin();
  for (auto motion : assets::make_default_motions()) {
    // Stamps from 1 s: ROS time 0 means "no stamp" to many tools.
    motion.start_stamp = 1.0;
    const auto path = fs::path(data_dir) / "motions" / (motion.held_out ? "held_out" : "train") /
                      (motion.name + ".bag");
    write_joint_motion_bag(path.string(), motion, "/joint_states", "world",
                           mannequin.links.front().name);
    fmt::print("wrote {} ({} frames, {:.1f} s)\n", path.string(), motion.num_frames(),
               motion.times.back());
  }
  auto grippers = assets::make_gripper_motion();
  grippers.start_stamp = 1.0;
  const auto path = fs::path(data_dir) / "motions" / "towel_grippers.bag";
  write_frame_motion_bag(path.string(), grippers, "world");
  fmt::print("wrote {} ({} frames)\n", path.string(), grippers.num_frames());
}

}  // namespace hood_cloth
