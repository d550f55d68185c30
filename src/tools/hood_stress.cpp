// hood_stress: the numerical-stability stress suite (issue 7): long rollouts of the default
// garments under faster motion, materials at and beyond the training ranges, other time steps, a
// teleported body and jerked grippers, with the network and the Newton reference side by side.
// Prints a table; writes OUTPUT.{jsonl,json,csv,txt}; a restart skips the runs OUTPUT.jsonl holds.
//   hood_stress [CASE...] [--frames 10000] [--newton-frames 1] [--conditions a,b]
//               [--solvers network,network+ls,network+limit+lift,newton] [--strain-limit 0.2]
//               [-o PREFIX] [--steps-csv DIR] [--bag DIR]
// A CASE is SCENE.yaml (its own motion) or SCENE.yaml:MOTION.bag. Default: the four default scenes.
#include <CLI/CLI.hpp>

#include <iostream>

#include "hood_cloth/stress/stress_suite.h"

int main(int argc, char** argv) {
  hood_cloth::stress::StressCommandOptions o;
  o.cases = {"config/scenes/skirt.yaml", "config/scenes/tube_top.yaml", "config/scenes/cape.yaml",
             "config/scenes/towel.yaml"};
  CLI::App app{"hood_cloth's stability stress suite: the network and Newton under abuse"};
  app.add_option("cases", o.cases, "SCENE.yaml or SCENE.yaml:MOTION.bag (default: see --help)");
  app.add_option("-n,--frames", o.frames, "motion frames of a network run (whole loops)")
      ->capture_default_str();
  app.add_option("--newton-frames", o.newton_frames, "motion frames of a Newton run (whole loops)")
      ->capture_default_str();
  app.add_option("--conditions", o.conditions, "conditions to run (default: all)")->delimiter(',');
  app.add_option("--solvers", o.solvers,
                 "newton, network, and the network with any of +ls (line-searched from coasting), "
                 "+limit (edge stretch limited to --strain-limit), +lift (free vertices inside the "
                 "body lifted out) in that order, e.g. network+limit+lift")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--strain-limit", o.strain_limit,
                 "the +limit runs' largest edge stretch (solver.strain_limit)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--weights", o.weights, "the network's model (.safetensors)")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "network engine threads (0: every core)")
      ->capture_default_str();
  app.add_option("--settle", o.suite.settle_frames, "steps at rest before and after the motion")
      ->capture_default_str();
  app.add_option("--event-every", o.suite.event_every, "motion frames between teleports or jerks")
      ->capture_default_str();
  app.add_option("-o,--output", o.output, "write OUTPUT.jsonl, .json, .csv and .txt");
  app.add_option("--machine", o.machine, "the machine, recorded in the outputs");
  app.add_option("--steps-csv", o.steps_csv_dir,
                 "folder for each run's per-step CSV (worst edges, deepest vertex, Newton's work)");
  app.add_option("--bag", o.bag_dir, "folder for each run's garment bag (every step, for rviz)");
  app.add_option("--blas-threads", o.blas_threads,
                 "OpenBLAS threads of Newton's CHOLMOD (not OPENBLAS_NUM_THREADS: the rollouts "
                 "depend on it)")
      ->capture_default_str();
  app.add_flag("--report-only", o.report_only,
               "run nothing: rewrite OUTPUT.json, .csv, .txt from OUTPUT.jsonl");
  CLI11_PARSE(app, argc, argv);
  for (int i = 0; i < argc; ++i) o.command += (i ? " " : "") + std::string(argv[i]);
  try {
    return hood_cloth::stress::run_stress_command(o);
  } catch (const std::exception& e) {
    std::cerr << "hood_stress: " << e.what() << "\n";
    return 1;
  }
}
