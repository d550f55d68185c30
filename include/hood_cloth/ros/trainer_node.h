// trainer_node: the project's self-supervised trainer (train/trainer.h) driven from ROS
// parameters, publishing its progress. It trains offline: nothing it does depends on live topics.
//
// Private parameters:
//   config         the training configuration as a parameter tree (e.g. config/train/default.yaml
//                  loaded with <rosparam command="load" ns="config" .../>), or
//   config_file    path of that YAML file (exactly one of the two)
//   output_dir     folder of the checkpoint, model.safetensors, log.csv, loss.png (required)
//   iterations     total iterations to reach (default -1: the config's)
//   fresh          ignore an existing checkpoint (default false: resume)
//   wait_for_subscribers  s to wait for a reader of ~progress before starting (default 0)
// Training motions: the config's data.train_motions bags (package:// URIs resolve through
// ROS_PACKAGE_PATH, or relative to config_file). Progress: ~progress (hood_cloth/TrainProgress)
// after every iteration. On shutdown (Ctrl-C) it stops after the current iteration and writes
// the checkpoint and the model, so a later run resumes there.
#pragma once

#include <ros/node_handle.h>

#include <memory>

namespace hood_cloth {

class TrainerNode {
 public:
  /// Reads and validates the parameters and the training configuration, loads the motions and
  /// builds the trainer (resuming from a checkpoint in output_dir unless ~fresh). Throws
  /// hood_cloth::Error (ParamError, TrainError, BagError, ...) naming the parameter or file.
  TrainerNode(ros::NodeHandle nh, ros::NodeHandle private_nh);
  ~TrainerNode();
  TrainerNode(const TrainerNode&) = delete;
  TrainerNode& operator=(const TrainerNode&) = delete;

  /// Trains to the target iteration count or until ROS shuts down, publishing progress; writes
  /// the checkpoint and the model at the end. Throws what the trainer throws.
  void run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hood_cloth
