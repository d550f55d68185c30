// hood_eval: a trained HOOD network against the Newton reference on held-out motions and a
// held-out garment (one-step energy ratio, rollouts, baselines). Prints a table, writes JSON.
//   hood_eval --config config/train/default.yaml --model out/train/model.safetensors
//             [--output eval.json] [--csv one_step.csv] [--frames 300] [--garments cape,skirt]
//             [--refine-iterations 1,3] [--refine-contact-rounds 6] [--motions NAME,...]
//             [--smoothing-iterations 3,10 | 0]
#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>

#include "hood_cloth/ros/training_motions.h"
#include "hood_cloth/train/evaluation.h"
#include "hood_cloth/train/torch_runtime.h"

int main(int argc, char** argv) {
  hood_cloth::reexec_with_passive_openmp(argv);
  CLI::App app{"Evaluate a trained HOOD network against the implicit Newton reference"};
  std::string config_path, model_path, output, csv;
  int frames = 0;
  std::vector<std::string> garments;
  std::vector<int> refine_iterations, smoothing_iterations;
  std::vector<std::string> motions;
  int refine_contact_rounds = -1;
  app.add_option("--config", config_path, "training configuration (YAML; its evaluation keys)")
      ->required();
  app.add_option("--model", model_path, "model file written by hood_train")->required();
  app.add_option("--output", output, "write the results as JSON here");
  app.add_option("--csv", csv, "write the one-step results (r, RMS, ms per step) as CSV here");
  app.add_option("--frames", frames, "rollout frames (default: the config's)");
  app.add_option("--garments", garments, "garments to evaluate (default: the config's)")
      ->delimiter(',');
  app.add_option("--refine-iterations", refine_iterations,
                 "Newton iterations from the network's step, one method each (network_newton_K; "
                 "default: the config's)")
      ->delimiter(',');
  app.add_option("--refine-contact-rounds", refine_contact_rounds,
                 "also roll out each network_newton_K with this many contact refresh rounds "
                 "(network_newton_K_refresh; default: the config's)");
  app.add_option("--smoothing-iterations", smoothing_iterations,
                 "Jacobi-PCG iterations from the network's line-searched step and from coasting, "
                 "two methods each (network_ls_pcg_K, pcg_K; 0: none; default: the config's)")
      ->delimiter(',');
  app.add_option("--motions", motions, "held-out motions to evaluate (default: all)")
      ->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  try {
    hood_cloth::TrainConfig config = hood_cloth::TrainConfig::load(config_path);
    if (frames > 0) config.eval.rollout_frames = frames;
    if (!garments.empty()) config.eval.garments = garments;
    if (!refine_iterations.empty()) config.eval.refine_iterations = refine_iterations;
    if (smoothing_iterations == std::vector<int>{0}) {
      config.eval.smoothing_iterations.clear();
    } else if (!smoothing_iterations.empty()) {
      config.eval.smoothing_iterations = smoothing_iterations;
    }
    if (refine_contact_rounds >= 0) config.eval.refine_contact_rounds = refine_contact_rounds;
    if (!motions.empty()) config.eval.motions = motions;
    for (int& f : config.eval.compare_frames) f = std::min(f, config.eval.rollout_frames);
    config.validate();
    const hood_cloth::EvalResult result =
        hood_cloth::evaluate(config, model_path, &std::cerr,
                             hood_cloth::read_training_motions(
                                 config.train_motions, config.held_out_motions, config_path));
    std::cout << hood_cloth::eval_table(result);
    if (!output.empty()) {
      std::ofstream out(output);
      out << hood_cloth::eval_json(result) << "\n";
      if (!out) throw hood_cloth::Error("hood_eval: cannot write " + output);
    }
    if (!csv.empty()) {
      std::ofstream out(csv);
      out << hood_cloth::eval_one_step_csv(result);
      if (!out) throw hood_cloth::Error("hood_eval: cannot write " + csv);
    }
  } catch (const std::exception& e) {
    std::cerr << "hood_eval: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
