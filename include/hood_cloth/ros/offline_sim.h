// The offline simulation command: a scene and a body-motion bag in, a bag of garment meshes
// (with the input stamps) and a JSON summary out. No roscore needed.
#pragma once

#include <string>

namespace hood_cloth {

struct OfflineSimOptions {
  std::string scene;          ///< scene YAML
  std::string motion;         ///< body-motion bag; "" = the scene's
  std::string frames_motion;  ///< bag with /tf for the scene's external frames; "" = the scene's
  std::string output;         ///< garment bag to write
  std::string summary;        ///< JSON summary to write ("" = none)
  int max_frames = 0;         ///< 0 = every input frame
  bool progress = true;       ///< progress bar on stderr
};

/// Runs the simulation and returns the process exit code (0 on success). Throws Error on bad
/// input (scene, bag, mesh, URDF), naming the file and the reason. The output bag is written to
/// a temporary file and renamed when complete.
int run_offline_simulation(const OfflineSimOptions& options);

}  // namespace hood_cloth
