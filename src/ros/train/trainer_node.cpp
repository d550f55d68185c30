#include "hood_cloth/ros/trainer_node.h"

#include <fmt/format.h>
#include <ros/ros.h>
#include <yaml-cpp/yaml.h>

#include <iostream>

#include "hood_cloth/TrainProgress.h"
#include "hood_cloth/physics/potential.h"
#include "hood_cloth/ros/node_params.h"
#include "hood_cloth/ros/training_motions.h"
#include "hood_cloth/train/trainer.h"

namespace hood_cloth {
namespace {

// A rosparam tree as YAML, so the trainer's own strict parser reads it (same keys, same errors
// as the file).
YAML::Node to_yaml(const XmlRpc::XmlRpcValue& v, const std::string& where) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(static_cast<bool>(const_cast<XmlRpc::XmlRpcValue&>(v)));
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(static_cast<int>(const_cast<XmlRpc::XmlRpcValue&>(v)));
    case XmlRpc::XmlRpcValue::TypeDouble:
      return YAML::Node(static_cast<double>(const_cast<XmlRpc::XmlRpcValue&>(v)));
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(const_cast<XmlRpc::XmlRpcValue&>(v)));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node out(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i)
        out.push_back(to_yaml(v[i], fmt::format("{}/{}", where, i)));
      return out;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node out(YAML::NodeType::Map);
      for (auto it = v.begin(); it != v.end(); ++it) {
        out[it->first] = to_yaml(it->second, where + "/" + it->first);
      }
      return out;
    }
    default:
      throw ParamError(fmt::format("{}: unsupported parameter type", where));
  }
}

template <typename T>
T param(const ros::NodeHandle& nh, const std::string& key, const T& fallback,
        const char* expected) {
  if (!nh.hasParam(key)) return fallback;
  T value;
  if (!nh.getParam(key, value)) {
    throw ParamError(fmt::format("{}: expected {}", nh.resolveName(key), expected));
  }
  return value;
}

}  // namespace

struct TrainerNode::Impl {
  TrainConfig config;
  TrainOptions options;
  ros::Publisher progress;
  std::unique_ptr<Trainer> trainer;
  std::int64_t target = 0;
  double wait_for_subscribers = 0;
};

TrainerNode::TrainerNode(ros::NodeHandle nh, ros::NodeHandle pnh) : impl_(new Impl) {
  (void)nh;
  Impl& m = *impl_;
  const std::string config_file = param<std::string>(pnh, "config_file", "", "a string");
  const bool has_tree = pnh.hasParam("config");
  if (has_tree == !config_file.empty()) {
    throw ParamError(
        fmt::format("{}: give exactly one of ~config (a parameter tree) and "
                    "~config_file (a YAML path)",
                    pnh.getNamespace()));
  }
  if (has_tree) {
    XmlRpc::XmlRpcValue tree;
    pnh.getParam("config", tree);
    const std::string where = pnh.resolveName("config");
    if (tree.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
      throw ParamError(fmt::format("{}: expected a mapping (the training YAML)", where));
    }
    m.config = TrainConfig::parse(YAML::Dump(to_yaml(tree, where)), where);
  } else {
    m.config = TrainConfig::load(config_file);
  }
  m.options.output_dir = param<std::string>(pnh, "output_dir", "", "a string");
  if (m.options.output_dir.empty()) {
    throw ParamError(
        fmt::format("{}: required (the folder for the weights)", pnh.resolveName("output_dir")));
  }
  const int iterations = param<int>(pnh, "iterations", -1, "an integer");
  if (iterations == 0 || iterations < -1) {
    throw ParamError(fmt::format("{}: must be > 0 or -1 (the config's), got {}",
                                 pnh.resolveName("iterations"), iterations));
  }
  m.options.iterations = iterations;
  m.options.resume = !param<bool>(pnh, "fresh", false, "a boolean");
  m.wait_for_subscribers = param<double>(pnh, "wait_for_subscribers", 0.0, "a number");
  if (!(m.wait_for_subscribers >= 0)) {
    throw ParamError(fmt::format("{}: must be >= 0 s", pnh.resolveName("wait_for_subscribers")));
  }
  // Data-parallel training (trainer.h): one trainer_node per rank, e.g. from train.launch.
  DistributedOptions& d = m.options.distributed;
  d.world_size = param<int>(pnh, "world_size", 1, "an integer");
  d.rank = param<int>(pnh, "rank", 0, "an integer");
  d.master_addr = param<std::string>(pnh, "master_addr", d.master_addr, "a string");
  d.master_port = param<int>(pnh, "master_port", d.master_port, "an integer");
  try {
    d.validate();
  } catch (const TrainError& e) {
    throw ParamError(fmt::format("{}: {}", pnh.resolveName("world_size"), e.what()));
  }
  m.options.log = &std::cout;
  m.options.motions =
      read_training_motions(m.config.train_motions, m.config.held_out_motions, config_file);
  m.target = iterations > 0 ? iterations : m.config.iterations;
  m.progress = pnh.advertise<hood_cloth::TrainProgress>("progress", 100);
  m.options.stop_requested = [] { return !ros::ok(); };
  m.options.on_iteration = [this](const LossRow& row, double rate) {
    Impl& s = *impl_;
    if (s.progress.getNumSubscribers() == 0) return;
    hood_cloth::TrainProgress msg;
    msg.header.stamp = ros::Time(ros::WallTime::now().toSec());
    msg.iteration = row.iteration + 1;
    msg.iterations_total = s.target;
    msg.rollout_steps = row.rollout_steps;
    msg.learning_rate = row.learning_rate;
    msg.collision_weight = row.collision_weight;
    for (int t = 0; t < IncrementalPotential::kNumTerms; ++t) {
      msg.term_names.push_back(IncrementalPotential::term_name(t));
      msg.terms.push_back(row.terms[t]);
    }
    msg.total = row.total;
    msg.excess = row.excess;
    msg.grad_norm = row.grad_norm;
    msg.warmup = row.warmup;
    msg.skipped_updates = row.skipped_updates;
    msg.iterations_per_second = rate;
    msg.seconds = row.seconds;
    s.progress.publish(msg);
  };
  m.trainer = std::make_unique<Trainer>(m.config, m.options);
}

TrainerNode::~TrainerNode() = default;

void TrainerNode::run() {
  const ros::WallTime deadline =
      ros::WallTime::now() + ros::WallDuration(impl_->wait_for_subscribers);
  while (impl_->progress.getNumSubscribers() == 0 && ros::WallTime::now() < deadline && ros::ok()) {
    ros::WallDuration(0.05).sleep();
  }
  impl_->trainer->run();
}

}  // namespace hood_cloth
