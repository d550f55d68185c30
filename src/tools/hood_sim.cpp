// hood_sim: offline simulation of a scene over a body-motion bag (no roscore).
#include <CLI/CLI.hpp>

#include <csignal>
#include <iostream>

#include "hood_cloth/ros/offline_sim.h"

namespace {
volatile std::sig_atomic_t stop_requested = 0;
void request_stop(int) { stop_requested = 1; }
}  // namespace

int main(int argc, char** argv) {
  hood_cloth::OfflineSimOptions o;
  o.stop = &stop_requested;  // Ctrl-C / SIGTERM: stop between frames, leave earlier output
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  CLI::App app{"Simulate the garments of a scene over a body-motion bag; write a garment bag."};
  app.add_option("scene", o.scene, "scene YAML")->required()->check(CLI::ExistingFile);
  app.add_option("-m,--motion", o.motion, "body-motion bag (default: the scene's)");
  app.add_option("--frames-motion", o.frames_motion, "bag with /tf of the scene's frames");
  app.add_option("-o,--output", o.output, "garment bag to write")->required();
  app.add_option("-s,--summary", o.summary, "JSON summary to write");
  app.add_option("--steps-csv", o.steps_csv,
                 "CSV of every step of every garment (worst edge, deepest vertex, iterations)");
  app.add_option("-n,--max-frames", o.max_frames, "stop after this many input frames");
  app.add_option("--solver", o.solver, "newton | network (default: the scene's solver.type)")
      ->check(CLI::IsMember({"newton", "network"}));
  app.add_option("--weights", o.weights, "network model .safetensors (default: the scene's)");
  app.add_flag("!--no-progress", o.progress, "no progress bar");
  CLI11_PARSE(app, argc, argv);
  try {
    return hood_cloth::run_offline_simulation(o);
  } catch (const std::exception& e) {
    std::cerr << "hood_sim: " << e.what() << "\n";
    return 1;
  }
}
