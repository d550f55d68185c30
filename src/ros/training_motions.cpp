#include "hood_cloth/ros/training_motions.h"

#include <filesystem>
#include <map>

#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/body/resource.h"
#include "hood_cloth/ros/bag_io.h"
#include "hood_cloth/sim/scene_config.h"

namespace hood_cloth {

std::vector<JointMotion> read_training_motions(const std::vector<std::string>& train,
                                               const std::vector<std::string>& held_out,
                                               const std::string& config_path) {
  const std::string base_dir = std::filesystem::path(config_path).parent_path().string();
  const assets::Mannequin mannequin = assets::make_mannequin();
  std::vector<std::string> joint_order;
  for (const auto& joint : mannequin.joints) joint_order.push_back(joint.name);
  // package://hood_cloth resolves to the package holding the config first (a source checkout
  // needs no ROS_PACKAGE_PATH), then through ROS_PACKAGE_PATH.
  std::map<std::string, std::string> packages;
  const std::string root = find_package_root(base_dir.empty() ? "." : base_dir);
  if (!root.empty()) packages["hood_cloth"] = root;
  ResourceResolver resolver(base_dir, packages);
  std::vector<JointMotion> motions;
  for (const auto* list : {&train, &held_out}) {
    for (const std::string& uri : *list) {
      const std::string path = resolver.resolve(uri);
      JointMotion motion = read_joint_motion_bag(path, "/joint_states", joint_order, "world",
                                                 mannequin.links.front().name, mannequin.rest_root);
      motion.held_out = list == &held_out;
      motions.push_back(std::move(motion));
    }
  }
  return motions;
}

}  // namespace hood_cloth
