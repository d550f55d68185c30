// hood_peers: Bullet's soft-body cloth, MuJoCo's composite cloth and the project's network
// and Newton stopped after K iterations against the converged Newton rollout on the project's
// scenes (issue 7). Prints a table; writes OUTPUT.{json,csv,txt,png} (png: error against time).
//   hood_peers [CASE...] [--frames 90] [--methods newton,newton1,...,network,bullet,mujoco]
//              [--weights A,B] [--refine-iterations 1,3] [--line-search] [-o PREFIX]
// A CASE is SCENE.yaml (its own motion) or SCENE.yaml:MOTION.bag. Default: the four default
// scenes and the evaluation's held-out garment (the cape) on its first held-out motion.
#include <CLI/CLI.hpp>

#include <iostream>

#include "hood_cloth/peers/compare.h"

int main(int argc, char** argv) {
  hood_cloth::peers::PeersCommandOptions o;
  o.cases = {"config/scenes/skirt.yaml", "config/scenes/tube_top.yaml", "config/scenes/cape.yaml",
             "config/scenes/towel.yaml",
             "config/scenes/cape.yaml:data/motions/held_out/jumping_jacks.bag"};
  CLI::App app{"Bullet and MuJoCo cloth against hood_cloth's Newton reference on its scenes"};
  app.add_option("cases", o.cases, "SCENE.yaml or SCENE.yaml:MOTION.bag (default: see --help)");
  app.add_option("-n,--frames", o.frames, "body frames (steps) per method")->capture_default_str();
  app.add_option("--methods", o.methods,
                 "newton, newtonK (K iterations per step), network, bullet, mujoco")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--weights", o.weights,
                 "the network's models (.safetensors), each PATH or LABEL=PATH; with several, "
                 "method network runs each as network:LABEL (LABEL: the file's folder name)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--refine-iterations", o.refine_iterations,
                 "also run each model with K Newton iterations from its step (network+newtonK)")
      ->delimiter(',');
  app.add_flag("--line-search", o.line_search,
               "also run each model with its step line-searched on the potential (network+ls)");
  app.add_option("-o,--output", o.output, "write OUTPUT.json, .csv, .txt and .png");
  app.add_option("--machine", o.machine, "the machine, recorded in the outputs");
  app.add_option("--bullet-substeps", o.bullet_substeps, "Bullet steps per frame")
      ->capture_default_str();
  app.add_option("--mujoco-substeps", o.mujoco_substeps, "MuJoCo steps per frame")
      ->capture_default_str();
  app.add_option("--mujoco-solver", o.mujoco_solver, "MuJoCo's solver: CG, Newton, PGS")
      ->capture_default_str();
  app.add_option("--dump", o.dump_dir, "write each method's last frame here as OBJ");
  app.add_option("--blas-threads", o.blas_threads,
                 "OpenBLAS threads of Newton's CHOLMOD (not OPENBLAS_NUM_THREADS: the rollouts "
                 "depend on it)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  for (int i = 0; i < argc; ++i) o.command += (i ? " " : "") + std::string(argv[i]);
  try {
    return hood_cloth::peers::run_peers_command(o);
  } catch (const std::exception& e) {
    std::cerr << "hood_peers: " << e.what() << "\n";
    return 1;
  }
}
