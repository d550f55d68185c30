// Helpers of the mocap tests: a two-bone arm as BVH text, URDF and map, and the mannequin.
#pragma once

#include <fmt/format.h>

#include <filesystem>
#include <string>
#include <vector>

#include "../common/temp_dir.h"
#include "hood_cloth/assets/mannequin.h"
#include "hood_cloth/body/body_model.h"
#include "hood_cloth/mocap/bvh.h"
#include "hood_cloth/mocap/kinematic_tree.h"
#include "hood_cloth/mocap/retarget.h"

namespace hood_cloth::mocap_test {

/// A BVH skeleton in centimetres: root "Hips" (6 channels), "Shoulder" 10 cm above it, "Elbow"
/// 30 cm further and an end site 25 cm beyond. `t_pose`: the arm points along +X (the
/// skeleton's left) in the rest pose, else straight down (-Y). `frames`: one line of 12 values
/// each (root x y z position and Z X Y rotation, Shoulder Z X Y, Elbow Z X Y).
inline std::string arm_bvh(const std::vector<std::vector<double>>& frames, bool t_pose = false,
                           double frame_time = 1.0 / 120) {
  const std::string bone = t_pose ? "30 0 0" : "0 -30 0";
  const std::string end = t_pose ? "25 0 0" : "0 -25 0";
  std::string text = fmt::format(
      "HIERARCHY\n"
      "ROOT Hips\n"
      "{{\n"
      "  OFFSET 0 0 0\n"
      "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "  JOINT Shoulder\n"
      "  {{\n"
      "    OFFSET 0 10 0\n"
      "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "    JOINT Elbow\n"
      "    {{\n"
      "      OFFSET {}\n"
      "      CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "      End Site\n"
      "      {{\n"
      "        OFFSET {}\n"
      "      }}\n"
      "    }}\n"
      "  }}\n"
      "}}\n"
      "MOTION\n"
      "Frames: {}\n"
      "Frame Time: {:.9f}\n",
      bone, end, frames.size(), frame_time);
  for (const auto& f : frames) {
    std::string line;
    for (const double v : f) line += fmt::format("{}{:.9g}", line.empty() ? "" : " ", v);
    text += line + "\n";
  }
  return text;
}

/// A URDF arm hanging along -z: base -> 3-axis shoulder (x, -y, z; limits +-2.5) -> upper_arm
/// -> elbow (axis -y: positive bends forward, 0..2.6) -> forearm, 0.30 m and 0.25 m bones.
inline std::string arm_urdf() {
  return R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="shoulder_x_link"/>
  <link name="shoulder_y_link"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <joint name="shoulder_x" type="revolute">
    <parent link="base"/><child link="shoulder_x_link"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2.5" upper="2.5" velocity="10" effort="10"/>
  </joint>
  <joint name="shoulder_y" type="revolute">
    <parent link="shoulder_x_link"/><child link="shoulder_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.5" upper="2.5" velocity="10" effort="10"/>
  </joint>
  <joint name="shoulder_z" type="revolute">
    <parent link="shoulder_y_link"/><child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="10" effort="10"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.6" velocity="10" effort="10"/>
  </joint>
</robot>
)";
}

/// The map of the arm: centimetres, the usual BVH axes, no start alignment or floor.
inline std::string arm_map(const std::string& extra = "") {
  return "bvh: {units: 0.01, axes: {forward: z, left: x, up: y}}\n"
         "root: {link: base, bvh: Hips, bvh_tip: Shoulder, link_tip: shoulder_x_link}\n"
         "bones:\n"
         "  - {link: upper_arm, bvh: Shoulder, bvh_tip: Elbow, link_tip: forearm}\n"
         "  - {link: forearm, bvh: Elbow, bvh_tip: Elbow_End, link_direction: [0, 0, -1]}\n"
         "floor: 0\n"
         "align_start: false\n" +
         extra;
}

/// The default mannequin as BodyModel (meshes written once per test binary to a temporary
/// folder laid out as the package) and as KinematicTree.
inline const BodyModel& mannequin_body() {
  static testing::TempDir dir;
  static const BodyModel body = [] {
    const auto urdf_dir = dir.path() / "data" / "mannequin";
    assets::write_mannequin(urdf_dir.string());
    BodyLoadOptions options;
    options.package_paths["hood_cloth"] = dir.path().string();
    return BodyModel::from_urdf_file((urdf_dir / "mannequin.urdf").string(), options);
  }();
  return body;
}

inline const KinematicTree& mannequin_tree() {
  static const KinematicTree tree = [] {
    const assets::Mannequin m = assets::make_mannequin();
    return KinematicTree::from_urdf_string(
        assets::mannequin_urdf(m, assets::mannequin_link_meshes(m)), "mannequin");
  }();
  return tree;
}

/// Path of a file of the repository.
inline std::string source_file(const std::string& relative) {
  return (std::filesystem::path(HOOD_SOURCE_DIR) / relative).string();
}

}  // namespace hood_cloth::mocap_test
