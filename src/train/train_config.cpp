#include "hood_cloth/train/train_config.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace hood_cloth {
namespace {

// Reads keys of one YAML map, remembering which were seen so that unknown ones are reported.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string where, std::string file)
      : node_(node), where_(std::move(where)), file_(std::move(file)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) {
      throw TrainError(fmt::format("{}: '{}' must be a map", file_, where_));
    }
  }
  template <class T>
  void get(const char* key, T* out) {
    known_.insert(key);
    if (!node_ || node_.IsNull()) return;
    const YAML::Node v = node_[key];
    if (!v) return;
    try {
      *out = v.as<T>();
    } catch (const YAML::Exception&) {
      throw TrainError(
          fmt::format("{}: '{}.{}' has an invalid value '{}'", file_, where_, key, YAML::Dump(v)));
    }
  }
  YAML::Node child(const char* key) {
    known_.insert(key);
    if (!node_ || node_.IsNull()) return YAML::Node();
    return node_[key];
  }
  std::string path(const char* key) const { return where_ + "." + key; }
  void finish() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (known_.count(key) == 0) {
        throw TrainError(fmt::format("{}: unknown key '{}{}' (known: {})", file_,
                                     where_.empty() ? "" : where_ + ".", key,
                                     fmt::join(known_, ", ")));
      }
    }
  }

 private:
  YAML::Node node_;
  std::string where_, file_;
  std::set<std::string> known_;
};

void require(bool ok, const std::string& file, const std::string& what) {
  if (!ok) throw TrainError(fmt::format("{}: {}", file, what));
}

// A chain of `base` files longer than this is taken for a cycle.
constexpr int kMaxBaseDepth = 8;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TrainError(fmt::format("{}: cannot open the training configuration", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TrainConfig parse_layer(const std::string& yaml, const std::string& name, int depth);

// The configuration a `base` key names, relative to the folder of the file that names it.
TrainConfig load_base(const std::string& base, const std::string& name, int depth) {
  namespace fs = std::filesystem;
  const fs::path path =
      fs::path(base).is_absolute() ? fs::path(base) : fs::path(name).parent_path() / base;
  if (depth >= kMaxBaseDepth) {
    throw TrainError(fmt::format("{}: 'base' chain deeper than {} files (a cycle?) at '{}'", name,
                                 kMaxBaseDepth, path.string()));
  }
  return parse_layer(read_text(path.string()), path.string(), depth + 1);
}

}  // namespace

int RolloutSchedule::steps_at(std::int64_t iteration) const {
  const std::int64_t steps = 1 + iteration / std::max<std::int64_t>(increase_every, 1);
  return static_cast<int>(std::min<std::int64_t>(steps, max_steps));
}

double CollisionRamp::weight_at(std::int64_t iteration) const {
  const double progress =
      ramp_iterations <= 0
          ? (iteration >= ramp_start ? 1.0 : 0.0)
          : std::clamp(static_cast<double>(iteration - ramp_start) / ramp_iterations, 0.0, 1.0);
  return start + (max - start) * progress;
}

TrainConfig TrainConfig::load(const std::string& path) {
  TrainConfig c = parse(read_text(path), path);
  c.path = path;
  return c;
}

TrainConfig TrainConfig::parse(const std::string& yaml, const std::string& name) {
  return parse_layer(yaml, name, 0);
}

namespace {

TrainConfig parse_layer(const std::string& yaml, const std::string& name, int depth) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw TrainError(fmt::format("{}: invalid YAML: {}", name, e.what()));
  }
  MapReader top(root, "", name);
  std::string base;
  top.get("base", &base);
  // This file's keys go over its base's (a whole list replaces the base's list).
  TrainConfig c = base.empty() ? TrainConfig() : load_base(base, name, depth);

  MapReader net(top.child("network"), "network", name);
  NetworkConfig& n = c.network;
  net.get("latent_size", &n.latent_size);
  net.get("mlp_hidden_layers", &n.mlp_hidden_layers);
  net.get("num_coarse_levels", &n.num_coarse_levels);
  net.get("schedule", &n.schedule);
  net.get("node_type_embedding_size", &n.node_type_embedding_size);
  net.get("level_embedding_size", &n.level_embedding_size);
  net.get("body_edge_radius", &n.body_edge_radius);
  net.get("jacobi_step_feature", &n.jacobi_step_feature);
  net.finish();

  MapReader mat(top.child("material_range"), "material_range", name);
  MaterialRange& r = n.material_range;
  mat.get("area_density_min", &r.area_density_min);
  mat.get("area_density_max", &r.area_density_max);
  mat.get("mu_min", &r.mu_min);
  mat.get("mu_max", &r.mu_max);
  mat.get("lambda_min", &r.lambda_min);
  mat.get("lambda_max", &r.lambda_max);
  mat.get("bending_min", &r.bending_min);
  mat.get("bending_max", &r.bending_max);
  mat.finish();

  MapReader phys(top.child("physics"), "physics", name);
  PhysicsParams& p = c.physics;
  phys.get("thickness", &p.thickness);
  phys.get("gravity", &p.gravity);
  phys.get("collision_eps", &p.collision_eps);
  phys.get("friction_mu", &p.friction_mu);
  phys.get("friction_radius", &p.friction_radius);
  phys.get("friction_smoothing", &p.friction_smoothing);
  phys.get("contact_search_radius", &p.contact_search_radius);
  phys.finish();
  // The Jacobi-step feature uses the training's physics; the model file keeps them.
  n.feature_thickness = p.thickness;
  n.feature_gravity = p.gravity;

  MapReader data(top.child("data"), "data", name);
  data.get("garments", &c.garments);
  data.get("train_motions", &c.train_motions);
  data.get("held_out_motions", &c.held_out_motions);
  data.get("noise", &c.noise);
  data.get("dt", &c.dt);
  data.get("settle_dt", &c.settle_dt);
  data.get("settle_probability", &c.settle_probability);
  data.get("moving_starts", &c.moving_starts);
  data.get("rest_start_probability", &c.rest_start_probability);
  data.get("relaxed_start_probability", &c.relaxed_start_probability);
  data.get("relaxed_trajectories", &c.relaxed_trajectories);
  data.get("relaxed_frames", &c.relaxed_frames);
  data.get("network_start_probability", &c.network_start_probability);
  data.get("network_start_max_steps", &c.network_start_max_steps);
  data.get("skinning_neighbors", &c.skinning_neighbors);
  data.get("skinning_smoothing", &c.skinning_smoothing);
  data.finish();

  MapReader opt(top.child("training"), "training", name);
  opt.get("iterations", &c.iterations);
  opt.get("batch_size", &c.batch_size);
  opt.get("seed", &c.seed);
  opt.get("warmup_iterations", &c.warmup_iterations);
  opt.get("learning_rate", &c.learning_rate);
  opt.get("lr_decay_rate", &c.lr_decay_rate);
  opt.get("lr_decay_iterations", &c.lr_decay_iterations);
  opt.get("grad_clip", &c.grad_clip);
  opt.get("loss_scale", &c.loss_scale);
  opt.get("loss_gap_floor", &c.loss_gap_floor);
  opt.get("loss_gap_ceiling", &c.loss_gap_ceiling);
  opt.get("threads", &c.threads);
  opt.get("checkpoint_every", &c.checkpoint_every);
  opt.get("log_every", &c.log_every);
  opt.get("plot_every", &c.plot_every);
  MapReader roll(opt.child("rollout"), "training.rollout", name);
  roll.get("increase_every", &c.rollout.increase_every);
  roll.get("max_steps", &c.rollout.max_steps);
  roll.finish();
  MapReader col(opt.child("collision_weight"), "training.collision_weight", name);
  col.get("start", &c.collision.start);
  col.get("max", &c.collision.max);
  col.get("ramp_start", &c.collision.ramp_start);
  col.get("ramp_iterations", &c.collision.ramp_iterations);
  col.finish();
  opt.finish();

  MapReader ev(top.child("evaluation"), "evaluation", name);
  ev.get("garments", &c.eval.garments);
  ev.get("rollout_frames", &c.eval.rollout_frames);
  ev.get("compare_frames", &c.eval.compare_frames);
  ev.get("one_step_samples", &c.eval.one_step_samples);
  ev.get("refine_iterations", &c.eval.refine_iterations);
  ev.get("refine_contact_rounds", &c.eval.refine_contact_rounds);
  ev.get("smoothing_iterations", &c.eval.smoothing_iterations);
  ev.get("motions", &c.eval.motions);
  ev.get("strain_limit", &c.eval.strain_limit);
  ev.finish();
  top.finish();

  c.path = name;
  c.validate();
  return c;
}

}  // namespace

void TrainConfig::validate() const {
  const std::string& f = path.empty() ? std::string("training config") : path;
  try {
    network.validate(f + ": network");
  } catch (const ModelError& e) {
    throw TrainError(e.what());
  }
  try {
    physics.validate(f + ": physics");
  } catch (const PhysicsError& e) {
    throw TrainError(e.what());
  }
  require(!garments.empty(), f, "data.garments must name at least one garment");
  require(train_motions.empty() == held_out_motions.empty(), f,
          "data.train_motions and data.held_out_motions must both be given or both be empty");
  require(std::isfinite(noise) && noise >= 0, f,
          fmt::format("data.noise must be >= 0 m, got {}", noise));
  require(std::isfinite(dt) && dt > 0, f, fmt::format("data.dt must be > 0 s, got {}", dt));
  require(std::isfinite(settle_dt) && settle_dt > 0, f,
          fmt::format("data.settle_dt must be > 0 s, got {}", settle_dt));
  require(settle_probability >= 0 && settle_probability <= 1, f,
          fmt::format("data.settle_probability must be in [0, 1], got {}", settle_probability));
  require(
      rest_start_probability >= 0 && rest_start_probability <= 1, f,
      fmt::format("data.rest_start_probability must be in [0, 1], got {}", rest_start_probability));
  require(rest_start_probability == 0 || moving_starts, f,
          "data.rest_start_probability needs data.moving_starts: true");
  require(relaxed_start_probability >= 0 && relaxed_start_probability <= 1, f,
          fmt::format("data.relaxed_start_probability must be in [0, 1], got {}",
                      relaxed_start_probability));
  require(relaxed_trajectories >= 1, f,
          fmt::format("data.relaxed_trajectories must be >= 1, got {}", relaxed_trajectories));
  require(relaxed_frames >= 2, f,
          fmt::format("data.relaxed_frames must be >= 2, got {}", relaxed_frames));
  require(network_start_probability >= 0 && network_start_probability <= 1, f,
          fmt::format("data.network_start_probability must be in [0, 1], got {}",
                      network_start_probability));
  require(network_start_max_steps >= 1 && network_start_max_steps <= 1000, f,
          fmt::format("data.network_start_max_steps must be in [1, 1000], got {}",
                      network_start_max_steps));
  require(skinning_neighbors >= 1, f,
          fmt::format("data.skinning_neighbors must be >= 1, got {}", skinning_neighbors));
  require(skinning_smoothing >= 0, f,
          fmt::format("data.skinning_smoothing must be >= 0, got {}", skinning_smoothing));
  require(iterations >= 0, f, fmt::format("training.iterations must be >= 0, got {}", iterations));
  require(batch_size >= 1, f, fmt::format("training.batch_size must be >= 1, got {}", batch_size));
  require(warmup_iterations >= 0, f,
          fmt::format("training.warmup_iterations must be >= 0, got {}", warmup_iterations));
  require(std::isfinite(learning_rate) && learning_rate > 0, f,
          fmt::format("training.learning_rate must be > 0, got {}", learning_rate));
  require(lr_decay_rate > 0 && lr_decay_rate <= 1, f,
          fmt::format("training.lr_decay_rate must be in (0, 1], got {}", lr_decay_rate));
  require(lr_decay_iterations >= 1, f,
          fmt::format("training.lr_decay_iterations must be >= 1, got {}", lr_decay_iterations));
  require(std::isfinite(grad_clip), f, "training.grad_clip must be finite");
  require(loss_scale == "energy" || loss_scale == "newton_gap", f,
          fmt::format("training.loss_scale must be energy or newton_gap, got '{}'", loss_scale));
  require(std::isfinite(loss_gap_floor) && loss_gap_floor > 0, f,
          fmt::format("training.loss_gap_floor must be > 0 J, got {}", loss_gap_floor));
  require(loss_gap_ceiling == 0 ||
              (std::isfinite(loss_gap_ceiling) && loss_gap_ceiling >= loss_gap_floor),
          f,
          fmt::format("training.loss_gap_ceiling must be 0 (none) or at least loss_gap_floor "
                      "({} J), got {}",
                      loss_gap_floor, loss_gap_ceiling));
  require(threads >= 0, f, fmt::format("training.threads must be >= 0, got {}", threads));
  require(checkpoint_every >= 1 && log_every >= 1 && plot_every >= 1, f,
          "training.checkpoint_every, log_every and plot_every must be >= 1");
  require(rollout.increase_every >= 1 && rollout.max_steps >= 1, f,
          "training.rollout.increase_every and max_steps must be >= 1");
  require(std::isfinite(collision.start) && std::isfinite(collision.max) && collision.start >= 0 &&
              collision.max >= 0 && collision.ramp_start >= 0 && collision.ramp_iterations >= 0,
          f, "training.collision_weight values must be finite and >= 0");
  require(eval.rollout_frames >= 1, f, "evaluation.rollout_frames must be >= 1");
  require(eval.one_step_samples >= 1, f, "evaluation.one_step_samples must be >= 1");
  for (const auto& [key, list] : {std::pair<const char*, const std::vector<int>*>{
                                      "refine_iterations", &eval.refine_iterations},
                                  {"smoothing_iterations", &eval.smoothing_iterations}}) {
    for (size_t i = 0; i < list->size(); ++i) {
      const int k = (*list)[i];
      require(k >= 1 && k <= 100, f, fmt::format("evaluation.{}: {} is outside [1, 100]", key, k));
      require(std::count(list->begin(), list->begin() + static_cast<std::ptrdiff_t>(i), k) == 0, f,
              fmt::format("evaluation.{}: {} appears twice", key, k));
    }
  }
  require(std::isfinite(eval.strain_limit) && eval.strain_limit > 0 && eval.strain_limit <= 10, f,
          fmt::format("evaluation.strain_limit: {} is outside (0, 10]", eval.strain_limit));
  require(eval.refine_contact_rounds >= 0 && eval.refine_contact_rounds <= 100, f,
          fmt::format("evaluation.refine_contact_rounds: {} is outside [0, 100]",
                      eval.refine_contact_rounds));
  for (int k : eval.compare_frames) {
    require(k >= 1 && k <= eval.rollout_frames, f,
            fmt::format("evaluation.compare_frames: {} is outside [1, rollout_frames]", k));
  }
}

std::string TrainConfig::to_yaml() const {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  const NetworkConfig& n = network;
  out << YAML::Key << "network" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "latent_size" << YAML::Value << n.latent_size;
  out << YAML::Key << "mlp_hidden_layers" << YAML::Value << n.mlp_hidden_layers;
  out << YAML::Key << "num_coarse_levels" << YAML::Value << n.num_coarse_levels;
  out << YAML::Key << "schedule" << YAML::Value << n.schedule;
  out << YAML::Key << "node_type_embedding_size" << YAML::Value << n.node_type_embedding_size;
  out << YAML::Key << "level_embedding_size" << YAML::Value << n.level_embedding_size;
  out << YAML::Key << "body_edge_radius" << YAML::Value << n.body_edge_radius;
  out << YAML::Key << "jacobi_step_feature" << YAML::Value << n.jacobi_step_feature;
  out << YAML::EndMap;
  const MaterialRange& r = n.material_range;
  out << YAML::Key << "material_range" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "area_density_min" << YAML::Value << r.area_density_min;
  out << YAML::Key << "area_density_max" << YAML::Value << r.area_density_max;
  out << YAML::Key << "mu_min" << YAML::Value << r.mu_min;
  out << YAML::Key << "mu_max" << YAML::Value << r.mu_max;
  out << YAML::Key << "lambda_min" << YAML::Value << r.lambda_min;
  out << YAML::Key << "lambda_max" << YAML::Value << r.lambda_max;
  out << YAML::Key << "bending_min" << YAML::Value << r.bending_min;
  out << YAML::Key << "bending_max" << YAML::Value << r.bending_max;
  out << YAML::EndMap;
  const PhysicsParams& p = physics;
  out << YAML::Key << "physics" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "thickness" << YAML::Value << p.thickness;
  out << YAML::Key << "gravity" << YAML::Value << p.gravity;
  out << YAML::Key << "collision_eps" << YAML::Value << p.collision_eps;
  out << YAML::Key << "friction_mu" << YAML::Value << p.friction_mu;
  out << YAML::Key << "friction_radius" << YAML::Value << p.friction_radius;
  out << YAML::Key << "friction_smoothing" << YAML::Value << p.friction_smoothing;
  out << YAML::Key << "contact_search_radius" << YAML::Value << p.contact_search_radius;
  out << YAML::EndMap;
  out << YAML::Key << "data" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "garments" << YAML::Value << YAML::Flow << garments;
  out << YAML::Key << "train_motions" << YAML::Value << YAML::Flow << train_motions;
  out << YAML::Key << "held_out_motions" << YAML::Value << YAML::Flow << held_out_motions;
  out << YAML::Key << "noise" << YAML::Value << noise;
  out << YAML::Key << "dt" << YAML::Value << dt;
  out << YAML::Key << "settle_dt" << YAML::Value << settle_dt;
  out << YAML::Key << "settle_probability" << YAML::Value << settle_probability;
  out << YAML::Key << "moving_starts" << YAML::Value << moving_starts;
  out << YAML::Key << "rest_start_probability" << YAML::Value << rest_start_probability;
  out << YAML::Key << "relaxed_start_probability" << YAML::Value << relaxed_start_probability;
  out << YAML::Key << "relaxed_trajectories" << YAML::Value << relaxed_trajectories;
  out << YAML::Key << "relaxed_frames" << YAML::Value << relaxed_frames;
  out << YAML::Key << "network_start_probability" << YAML::Value << network_start_probability;
  out << YAML::Key << "network_start_max_steps" << YAML::Value << network_start_max_steps;
  out << YAML::Key << "skinning_neighbors" << YAML::Value << skinning_neighbors;
  out << YAML::Key << "skinning_smoothing" << YAML::Value << skinning_smoothing;
  out << YAML::EndMap;
  out << YAML::Key << "training" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "iterations" << YAML::Value << iterations;
  out << YAML::Key << "batch_size" << YAML::Value << batch_size;
  out << YAML::Key << "seed" << YAML::Value << seed;
  out << YAML::Key << "warmup_iterations" << YAML::Value << warmup_iterations;
  out << YAML::Key << "learning_rate" << YAML::Value << learning_rate;
  out << YAML::Key << "lr_decay_rate" << YAML::Value << lr_decay_rate;
  out << YAML::Key << "lr_decay_iterations" << YAML::Value << lr_decay_iterations;
  out << YAML::Key << "grad_clip" << YAML::Value << grad_clip;
  out << YAML::Key << "loss_scale" << YAML::Value << loss_scale;
  out << YAML::Key << "loss_gap_floor" << YAML::Value << loss_gap_floor;
  out << YAML::Key << "loss_gap_ceiling" << YAML::Value << loss_gap_ceiling;
  out << YAML::Key << "threads" << YAML::Value << threads;
  out << YAML::Key << "checkpoint_every" << YAML::Value << checkpoint_every;
  out << YAML::Key << "log_every" << YAML::Value << log_every;
  out << YAML::Key << "plot_every" << YAML::Value << plot_every;
  out << YAML::Key << "rollout" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "increase_every" << YAML::Value << rollout.increase_every;
  out << YAML::Key << "max_steps" << YAML::Value << rollout.max_steps;
  out << YAML::EndMap;
  out << YAML::Key << "collision_weight" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "start" << YAML::Value << collision.start;
  out << YAML::Key << "max" << YAML::Value << collision.max;
  out << YAML::Key << "ramp_start" << YAML::Value << collision.ramp_start;
  out << YAML::Key << "ramp_iterations" << YAML::Value << collision.ramp_iterations;
  out << YAML::EndMap;
  out << YAML::EndMap;
  out << YAML::Key << "evaluation" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "garments" << YAML::Value << YAML::Flow << eval.garments;
  out << YAML::Key << "rollout_frames" << YAML::Value << eval.rollout_frames;
  out << YAML::Key << "compare_frames" << YAML::Value << YAML::Flow << eval.compare_frames;
  out << YAML::Key << "one_step_samples" << YAML::Value << eval.one_step_samples;
  out << YAML::Key << "refine_iterations" << YAML::Value << YAML::Flow << eval.refine_iterations;
  out << YAML::Key << "refine_contact_rounds" << YAML::Value << eval.refine_contact_rounds;
  out << YAML::Key << "smoothing_iterations" << YAML::Value << YAML::Flow
      << eval.smoothing_iterations;
  out << YAML::Key << "motions" << YAML::Value << YAML::Flow << eval.motions;
  out << YAML::Key << "strain_limit" << YAML::Value << eval.strain_limit;
  out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace hood_cloth
