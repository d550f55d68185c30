// The offline simulation command: a scene and a body-motion bag in, a bag of garment meshes
// (with the input stamps) and a JSON summary out. No roscore needed.
#pragma once

#include <csignal>
#include <string>

namespace hood_cloth {

struct OfflineSimOptions {
  std::string scene;          ///< scene YAML
  std::string motion;         ///< body-motion bag; "" = the scene's
  std::string frames_motion;  ///< bag with /tf for the scene's external frames; "" = the scene's
  std::string output;         ///< garment bag to write
  std::string summary;        ///< JSON summary to write ("" = none)
  /// CSV of every step of every garment to write ("" = none): step, time (s), Newton
  /// iterations, convergence and relative residual, energy (J), the most stretched edge (strain
  /// and its two vertices), the largest compression, the deepest vertex inside the body (mm and
  /// vertex), and the finite / asleep / fallback flags: where and when a run goes wrong.
  std::string steps_csv;
  std::string solver;  ///< "newton" or "network"; "" = the scene's solver.type
  /// Network model (.safetensors: path, relative to the working directory, or package:// URI);
  /// "" = the scene's solver.weights.
  std::string weights;
  int max_frames = 0;    ///< 0 = every input frame
  bool progress = true;  ///< progress bar on stderr
  /// Set asynchronously (a signal handler) to stop the run between frames: the partial output
  /// is removed and any earlier output at options.output is left untouched. nullptr = never.
  const volatile std::sig_atomic_t* stop = nullptr;
};

/// Exit code of a run stopped through OfflineSimOptions::stop (128 + SIGINT, as a shell reports).
constexpr int kOfflineSimInterrupted = 130;

/// Runs the simulation with the scene's solver (or options.solver / options.weights) and
/// returns the process exit code (0 on success, 2 when a garment became non-finite,
/// kOfflineSimInterrupted when options.stop was set before the last frame). Throws
/// Error on bad input (scene, bag, mesh, URDF, network model), naming the file and the reason. The
/// output bag is written to `<output>.partial` and renamed when complete, so a run that fails,
/// is stopped or is killed never replaces an earlier output (a SIGKILL leaves the .partial file
/// behind; the next run overwrites it).
int run_offline_simulation(const OfflineSimOptions& options);

}  // namespace hood_cloth
