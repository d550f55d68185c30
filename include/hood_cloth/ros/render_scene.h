// Pictures of scenes: the body and garments at rest, or at one frame of a simulated garment bag.
#pragma once

#include <string>
#include <vector>

namespace hood_cloth {

struct RenderSceneOptions {
  std::vector<std::string> scenes;  ///< one panel per scene, left to right
  std::string garment_bag;          ///< "" = rest pose; else a bag written by hood_sim (one scene)
  double time = -1;                 ///< s from the bag's first frame; < 0 = the middle frame
  std::string output;               ///< PNG
  int width = 480, height = 640;    ///< per panel
};

/// Renders and writes the PNG. Throws Error naming the bad scene, bag or output file.
void render_scenes(const RenderSceneOptions& options);

}  // namespace hood_cloth
