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
  std::string solver;         ///< "newton" or "network"; "" = the scene's solver.type
  /// Network model (.safetensors: path, relative to the working directory, or package:// URI);
  /// "" = the scene's solver.weights.
  std::string weights;
  int max_frames = 0;    ///< 0 = every input frame
  bool progress = true;  ///< progress bar on stderr
};

/// Runs the simulation with the scene's solver (or options.solver / options.weights) and
/// returns the process exit code (0 on success, 2 when a garment became non-finite). Throws
/// Error on bad input (scene, bag, mesh, URDF, network model), naming the file and the reason. The
/// output bag is written to a temporary file and renamed when complete.
int run_offline_simulation(const OfflineSimOptions& options);

}  // namespace hood_cloth
