#include "hood_cloth/train/trainer.h"

#include <fmt/format.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "hood_cloth/model/model_file.h"
#include "hood_cloth/physics/newton.h"
#include "hood_cloth/train/network.h"
#include "hood_cloth/train/physics_loss.h"
#include "hood_cloth/train/torch_runtime.h"
#include "hood_cloth/train/training_data.h"
#include "hood_cloth/viz/plot.h"

namespace hood_cloth {
namespace fs = std::filesystem;
namespace {

constexpr const char* kCheckpoint = "checkpoint.safetensors";
constexpr const char* kModel = "model.safetensors";
constexpr const char* kCsv = "log.csv";
constexpr const char* kPlot = "loss.png";
constexpr const char* kOptimizerTensor = "trainer.optimizer";

const char* kCsvHeader =
    "iteration,rollout_steps,learning_rate,collision_weight,total,stretch,bend,gravity,inertia,"
    "collision,friction,excess,grad_norm,seconds,warmup,lead_steps,skipped_updates";

std::string csv_row(const LossRow& r) {
  std::string s = fmt::format("{},{},{:.6g},{:.6g},{:.10g}", r.iteration, r.rollout_steps,
                              r.learning_rate, r.collision_weight, r.total);
  for (double t : r.terms) s += fmt::format(",{:.10g}", t);
  s += fmt::format(",{:.10g},{:.6g},{:.6g},{},{},{}", r.excess, r.grad_norm, r.seconds,
                   r.warmup ? 1 : 0, r.lead_steps, r.skipped_updates);
  return s;
}

// Rows of an existing log with iteration < `before` (a resumed run rewrites what came later).
std::vector<LossRow> read_csv(const fs::path& path, std::int64_t before) {
  std::vector<LossRow> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    // 15 cells: logs from before lead_steps; 16: from before skipped_updates.
    if (v.size() < 15 || v.size() > 17) continue;
    LossRow r;
    r.iteration = static_cast<std::int64_t>(v[0]);
    if (r.iteration >= before) break;
    r.rollout_steps = static_cast<int>(v[1]);
    r.learning_rate = v[2];
    r.collision_weight = v[3];
    r.total = v[4];
    for (int t = 0; t < IncrementalPotential::kNumTerms; ++t) r.terms[t] = v[5 + t];
    r.excess = v[11];
    r.grad_norm = v[12];
    r.seconds = v[13];
    r.warmup = v[14] != 0;
    r.lead_steps = v.size() > 15 ? static_cast<int>(v[15]) : 0;
    r.skipped_updates = v.size() > 16 ? static_cast<int>(v[16]) : 0;
    rows.push_back(r);
  }
  return rows;
}

std::string duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = static_cast<long>(seconds);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s / 60) % 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

}  // namespace

// A converged Newton rollout of one garment, motion and material from rest at frame 0: the
// relaxed start states (data.relaxed_start_probability).
struct RelaxedTrajectory {
  int garment = 0, motion = 0;
  Material material;
  std::vector<Points> x;  // x[k]: the garment at frame k

  // A start at `frame` that follows the motion (evaluation protocol), no noise.
  SequenceStart start(int frame) const {
    SequenceStart s;
    s.garment = garment;
    s.motion = motion;
    s.material = material;
    s.settle = false;
    s.training_protocol = false;
    s.frame = frame;
    return s;
  }
};

struct Trainer::Impl {
  TrainConfig config;
  TrainOptions options;
  fs::path out_dir;
  TrainingData data;
  std::vector<int> train_motions;
  std::vector<ScheduleStep> steps;
  HoodNetwork net{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer;
  Normalizers norm;
  GraphBuilder builder;
  GraphBatch batch;
  std::mt19937_64 rng;
  NewtonSolver gap_solver{gap_solver_options()};  // training.loss_scale: newton_gap
  std::vector<RelaxedTrajectory> relaxed;
  std::unique_ptr<Communicator> comm;
  int rank = 0, world_size = 1, local_batch = 0;
  std::int64_t iteration = 0;
  std::int64_t target = 0;
  std::vector<LossRow> history;
  double elapsed = 0;  // training seconds before this run

  Impl(const TrainConfig& c, const TrainOptions& o)
      : config(c),
        options(o),
        out_dir(o.output_dir),
        data(c.garments, c.network, skinning_options(c), o.motions),
        train_motions(data.motion_indices(false)),
        steps(c.network.steps()),
        norm(Normalizers::for_config(c.network)),
        builder(c.network),
        rng(c.seed) {
    config.validate();
    if (train_motions.empty()) throw TrainError("hood_train: no training motions");
    if (options.output_dir.empty()) throw TrainError("hood_train: no output folder given");
    options.distributed.validate();
    rank = options.distributed.rank;
    world_size = options.distributed.world_size;
    if (config.batch_size % world_size != 0) {
      throw TrainError(fmt::format(
          "hood_train: training.batch_size {} (the combined batch) does not divide by the world "
          "size {}",
          config.batch_size, world_size));
    }
    local_batch = config.batch_size / world_size;
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec || !fs::is_directory(out_dir)) {
      throw TrainError(
          fmt::format("hood_train: cannot create output folder '{}'", out_dir.string()));
    }
    target = options.iterations >= 0 ? options.iterations : config.iterations;
    const int threads = configure_torch_runtime(config.threads);
    if (threads > 1 && !openmp_wait_policy_passive()) {
      log("OMP_WAIT_POLICY is not PASSIVE: libtorch's idle threads busy-wait and steal the "
          "cores (several times slower on few cores); hood_train sets it itself");
    }
    torch::manual_seed(config.seed);
    net = HoodNetwork(config.network);
    optimizer = std::make_unique<torch::optim::Adam>(
        net->parameters(), torch::optim::AdamOptions(config.learning_rate));
    if (config.warmup_iterations == 0) norm.freeze();
    build_relaxed_trajectories();
    if (options.resume && fs::exists(out_dir / kCheckpoint)) resume();
    comm = std::make_unique<Communicator>(options.distributed);
    if (world_size > 1) check_ranks_agree();
  }

  // The relaxed start states: Newton rollouts from a generator of their own (seeded by the
  // config's seed), so they are the same on every rank and after a resume, and the training
  // draws are those of a run without them.
  void build_relaxed_trajectories() {
    if (config.relaxed_start_probability <= 0) return;
    const auto t0 = std::chrono::steady_clock::now();
    std::mt19937_64 r(config.seed ^ 0x72656c61786564ULL);
    NewtonSolver newton;
    for (int j = 0; j < config.relaxed_trajectories; ++j) {
      // A build can take minutes: a stop request (Ctrl-C) ends it rather than waiting.
      if (options.stop_requested && options.stop_requested()) {
        throw TrainError("hood_train: stopped while building the relaxed starts");
      }
      const auto t_start = std::chrono::steady_clock::now();
      RelaxedTrajectory t;
      t.garment =
          std::uniform_int_distribution<int>(0, static_cast<int>(data.garments().size()) - 1)(r);
      t.motion =
          train_motions[std::uniform_int_distribution<size_t>(0, train_motions.size() - 1)(r)];
      t.material = sample_material(config.network.material_range, r);
      Sequence seq(data, t.start(0), config.physics, config.dt, config.settle_dt, r);
      const int frames = std::min(config.relaxed_frames,
                                  data.sequence_length(data.garments()[t.garment], t.motion) - 1);
      t.x.push_back(seq.x_curr());
      for (int k = 0; k < frames; ++k) {
        seq.prepare_step();
        Points x = 2.0 * seq.x_curr() - seq.x_prev();
        newton.solve(seq.potential(), seq.step_inputs(), x);
        seq.finish_step(x);
        t.x.push_back(seq.x_curr());
      }
      log(fmt::format(
          "relaxed starts {}/{}: {} on {}, {} frames in {:.1f} s", j + 1,
          config.relaxed_trajectories, data.garments()[t.garment].name,
          data.motions()[t.motion].name, frames,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count()));
      relaxed.push_back(std::move(t));
    }
    log(fmt::format("relaxed starts: {} Newton rollouts in {:.1f} s", relaxed.size(),
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
  }

  // Every rank must start from the same iteration and parameters (the same checkpoint).
  void check_ranks_agree() {
    double checksum = 0;
    for (const auto& p : net->parameters()) checksum += p.sum().item<double>();
    torch::Tensor mine = torch::tensor({static_cast<double>(iteration), checksum}, torch::kFloat64);
    torch::Tensor all = mine.clone();
    comm->all_reduce_sum(all);
    const torch::Tensor expected = mine * static_cast<double>(world_size);
    if (!torch::allclose(all, expected, 1e-12, 0.0)) {
      throw TrainError(fmt::format(
          "hood_train: rank {} starts at iteration {} but the ranks disagree on the iteration "
          "or the parameters (each rank must resume from the same checkpoint in its "
          "--output-dir, or none)",
          rank, iteration));
    }
  }

  // The sum over ranks of a vector of doubles, in place.
  void sum_over_ranks(std::vector<double>& v) {
    if (world_size == 1 || v.empty()) return;
    torch::Tensor t =
        torch::from_blob(v.data(), {static_cast<std::int64_t>(v.size())}, torch::kFloat64).clone();
    comm->all_reduce_sum(t);
    std::copy(t.data_ptr<double>(), t.data_ptr<double>() + v.size(), v.begin());
  }

  // Averages the gradients over the ranks: flattened into one buffer, one all-reduce. A
  // parameter no rank used keeps an undefined gradient, so Adam skips it as in one process.
  void average_gradients() {
    if (world_size == 1) return;
    const std::vector<torch::Tensor> params = net->parameters();
    std::vector<torch::Tensor> parts;
    std::vector<float> used;  // per parameter: 1 where this rank has a gradient
    for (const auto& p : params) {
      const bool defined = p.grad().defined();
      parts.push_back(defined ? p.grad().reshape({-1}) : torch::zeros({p.numel()}));
      used.push_back(defined ? 1.0f : 0.0f);
    }
    parts.push_back(torch::tensor(used));
    torch::Tensor flat = torch::cat(parts);
    comm->all_reduce_sum(flat);
    const auto* users = flat.data_ptr<float>() + (flat.numel() - used.size());
    flat.div_(static_cast<double>(world_size));
    std::int64_t offset = 0;
    for (size_t i = 0; i < params.size(); ++i) {
      torch::Tensor p = params[i];
      const std::int64_t n = p.numel();
      if (users[i] > 0) {
        p.mutable_grad() = flat.narrow(0, offset, n).view_as(p).clone();
      } else {
        p.mutable_grad() = torch::Tensor();
      }
      offset += n;
    }
  }

  // Combines the ranks' warm-up statistics (sums and counts add up) before the freeze.
  void combine_normalizers() {
    if (world_size == 1) return;
    std::vector<FeatureNormalizer*> all{&norm.node, &norm.body_edge, &norm.output};
    for (auto& e : norm.edge) all.push_back(&e);
    std::vector<double> packed;
    for (const FeatureNormalizer* f : all) {
      packed.push_back(f->count());
      packed.insert(packed.end(), f->sum().begin(), f->sum().end());
      packed.insert(packed.end(), f->sum_squares().begin(), f->sum_squares().end());
    }
    sum_over_ranks(packed);
    size_t at = 0;
    for (FeatureNormalizer* f : all) {
      const size_t n = static_cast<size_t>(f->size());
      const double count = packed[at++];
      std::vector<double> sum(packed.begin() + at, packed.begin() + at + n);
      at += n;
      std::vector<double> squares(packed.begin() + at, packed.begin() + at + n);
      at += n;
      *f =
          FeatureNormalizer::from_sums(f->size(), count, std::move(sum), std::move(squares), false);
    }
  }

  void resume() {
    const std::string path = (out_dir / kCheckpoint).string();
    TensorFile f = read_safetensors(path);
    const auto opt = f.tensors.find(kOptimizerTensor);
    if (opt == f.tensors.end()) {
      throw TrainError(fmt::format("{}: not a hood_train checkpoint (no optimiser state)", path));
    }
    const Tensor optimizer_bytes = opt->second;
    f.tensors.erase(opt);
    const ModelData m = model_from_tensors(f, path);
    if (m.config.to_json() != config.network.to_json()) {
      throw TrainError(
          fmt::format("{}: the checkpoint's network config {} differs from the "
                      "training config's {}",
                      path, m.config.to_json(), config.network.to_json()));
    }
    import_weights(m, net);
    norm = m.normalizers;
    const auto meta = [&](const char* key) {
      const auto it = m.metadata.find(key);
      if (it == m.metadata.end()) {
        throw TrainError(fmt::format("{}: metadata '{}' is missing", path, key));
      }
      return it->second;
    };
    iteration = std::stoll(meta("trainer.iteration"));
    elapsed = std::stod(meta("trainer.elapsed_seconds"));
    std::istringstream rs(meta("trainer.rng"));
    rs >> rng;
    std::istringstream os(std::string(optimizer_bytes.bytes.begin(), optimizer_bytes.bytes.end()));
    torch::load(*optimizer, os);
    history = read_csv(out_dir / kCsv, iteration);
    log(fmt::format("resumed from {} at iteration {}", path, iteration));
  }

  void log(const std::string& line) const {
    if (options.log == nullptr || rank != 0) return;
    *options.log << "[hood_train] " << line << std::endl;
  }

  double learning_rate(std::int64_t it) const {
    return config.learning_rate *
           std::pow(config.lr_decay_rate, static_cast<double>(it / config.lr_decay_iterations));
  }

  std::unique_ptr<Sequence> make_sequence(std::mt19937_64& r, int rollout, bool settle,
                                          double collision_weight) const {
    if (!relaxed.empty() &&
        std::uniform_real_distribution<double>(0.0, 1.0)(r) < config.relaxed_start_probability) {
      return make_relaxed_sequence(r, rollout, collision_weight);
    }
    SequenceStart s;
    s.garment =
        std::uniform_int_distribution<int>(0, static_cast<int>(data.garments().size()) - 1)(r);
    s.motion = train_motions[std::uniform_int_distribution<size_t>(0, train_motions.size() - 1)(r)];
    s.settle = settle;
    // A moving start follows the motion from its first step, as evaluation states do.
    s.training_protocol = settle || !config.moving_starts;
    s.shared_noise = config.moving_starts;
    s.at_rest = !s.training_protocol && config.rest_start_probability > 0 &&
                std::uniform_real_distribution<double>(0.0, 1.0)(r) < config.rest_start_probability;
    const int length = data.sequence_length(data.garments()[s.garment], s.motion);
    const int hi = std::max(1, length - rollout - 1);
    s.frame = std::uniform_int_distribution<int>(1, hi)(r);
    s.material = sample_material(config.network.material_range, r);
    s.noise = config.noise;
    auto seq = std::make_unique<Sequence>(data, s, config.physics, config.dt, config.settle_dt, r);
    seq->mutable_potential().mutable_params().collision_weight = collision_weight;
    return seq;
  }

  static NewtonOptions gap_solver_options() {
    NewtonOptions o;
    o.max_iterations = 1;
    return o;
  }

  // The divisor of a sequence's step loss (training.loss_scale): 1, or the energy one Newton
  // iteration from the coasting step `coast` (energy `coast_energy`, J) gains,
  // E(coast) - E(x_1) (J, at least loss_gap_floor, at most loss_gap_ceiling when that is set).
  double loss_divisor(const Sequence& s, Points coast, double coast_energy) {
    if (config.loss_scale != "newton_gap") return 1.0;
    gap_solver.solve(s.potential(), s.step_inputs(), coast);
    const double gap = coast_energy - s.potential().value(coast);
    const double divisor =
        std::isfinite(gap) ? std::max(gap, config.loss_gap_floor) : config.loss_gap_floor;
    return config.loss_gap_ceiling > 0 ? std::min(divisor, config.loss_gap_ceiling) : divisor;
  }

  // A sequence from a frame of a relaxed trajectory, following the motion from there.
  std::unique_ptr<Sequence> make_relaxed_sequence(std::mt19937_64& r, int rollout,
                                                  double collision_weight) const {
    const RelaxedTrajectory& t =
        relaxed[std::uniform_int_distribution<size_t>(0, relaxed.size() - 1)(r)];
    const int length = data.sequence_length(data.garments()[t.garment], t.motion);
    const int last = std::min(static_cast<int>(t.x.size()) - 1, length - rollout - 1);
    const int frame = std::uniform_int_distribution<int>(1, std::max(1, last))(r);
    auto seq = std::make_unique<Sequence>(data, t.start(frame), config.physics, config.dt,
                                          config.settle_dt, r);
    seq->set_start_state(t.x[static_cast<size_t>(frame) - 1], t.x[static_cast<size_t>(frame)]);
    seq->mutable_potential().mutable_params().collision_weight = collision_weight;
    return seq;
  }

  // One step of every sequence: graph, forward, optional update, energies; advances them.
  void step(std::vector<std::unique_ptr<Sequence>>& seqs, const std::vector<ClothTensors>& cloth,
            bool accumulate, bool update, LossRow* row) {
    for (auto& s : seqs) s->prepare_step();
    builder.begin(&batch);
    for (auto& s : seqs) builder.add(s->graph_input(), &batch);
    builder.finish(&batch);
    if (accumulate) {
      accumulate_batch(batch, &norm);
      std::vector<float> acc;
      for (auto& s : seqs) {
        const Points& a = s->skinned_acceleration();
        acc.assign(a.data(), a.data() + a.size());
        norm.output.accumulate(acc.data(), a.rows(), 3);
      }
    }
    normalize_batch(norm, &batch);
    // The coasting energy of each sequence's step: the baseline of the logged excess and of
    // the Newton-gap divisor.
    std::vector<Points> coast(seqs.size());
    std::vector<double> coast_energy(seqs.size());
    for (size_t i = 0; i < seqs.size(); ++i) {
      coast[i] = seqs[i]->coasting_step();
      coast_energy[i] = seqs[i]->potential().value(coast[i]);
    }
    const GraphTensors g = to_tensors(batch, steps);
    torch::Tensor x_next;
    {
      std::optional<torch::NoGradGuard> no_grad;
      if (!update) no_grad.emplace();
      x_next = integrate(g, net->forward(g), norm.output);
      if (update) {
        torch::Tensor loss = torch::zeros({}, torch::kFloat32);
        for (size_t i = 0; i < seqs.size(); ++i) {
          const StepTensors st = StepTensors::build(seqs[i]->potential(), torch::kFloat32);
          const int off = batch.cloth_offset[i], n = batch.cloth_offset[i + 1] - off;
          loss = loss +
                 physics_loss(cloth[i], st, seqs[i]->potential().params(), x_next.narrow(0, off, n))
                         .total() /
                     loss_divisor(*seqs[i], coast[i], coast_energy[i]);
        }
        loss = loss / static_cast<double>(seqs.size());  // the combined batch's mean, once
                                                         // averaged over the ranks
        optimizer->zero_grad();
        loss.backward();
        average_gradients();
        const double max_norm =
            config.grad_clip > 0 ? config.grad_clip : std::numeric_limits<double>::infinity();
        const double grad_norm = torch::nn::utils::clip_grad_norm_(net->parameters(), max_norm);
        row->grad_norm += grad_norm / row->rollout_steps;
        if (std::isfinite(grad_norm)) {
          optimizer->step();
        } else {
          // A non-finite gradient would poison Adam's moments for good: skip the update.
          ++row->skipped_updates;
        }
      }
    }
    const Points all = tensor_points(x_next);
    const double weight = 1.0 / (static_cast<double>(seqs.size()) * row->rollout_steps);
    for (size_t i = 0; i < seqs.size(); ++i) {
      Sequence& s = *seqs[i];
      const int off = batch.cloth_offset[i], n = batch.cloth_offset[i + 1] - off;
      const Points x = all.middleRows(off, n);
      EnergyTerms e;
      const double total = s.potential().value(x, &e);
      for (int t = 0; t < IncrementalPotential::kNumTerms; ++t) row->terms[t] += weight * e[t];
      row->total += weight * total;
      row->excess += weight * (total - coast_energy[i]);
      s.finish_step(x);
    }
  }

  LossRow iterate() {
    const auto t0 = std::chrono::steady_clock::now();
    LossRow row;
    row.iteration = iteration;
    row.rollout_steps = config.rollout.steps_at(iteration);
    row.collision_weight = config.collision.weight_at(iteration);
    row.learning_rate = learning_rate(iteration);
    row.warmup = iteration < config.warmup_iterations;
    for (auto& group : optimizer->param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(row.learning_rate);
    }
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // The combined batch is drawn from the trainer's generator whatever the world size: per
    // sequence a settle decision and a seed of its own; this rank builds its share.
    std::vector<std::pair<bool, std::uint64_t>> draws;
    for (int b = 0; b < config.batch_size; ++b) {
      const bool settle =
          (row.rollout_steps > 1 && !config.moving_starts) || u(rng) < config.settle_probability;
      draws.emplace_back(settle, rng());
    }
    // Steps the network advances the batch without gradient before the loss steps
    // (data.network_start_probability); drawn only where the option is on.
    int lead = 0;
    if (!row.warmup && config.network_start_probability > 0 &&
        u(rng) < config.network_start_probability) {
      lead = std::uniform_int_distribution<int>(1, config.network_start_max_steps)(rng);
    }
    std::vector<std::unique_ptr<Sequence>> seqs;
    std::vector<ClothTensors> cloth;
    for (int b = rank * local_batch; b < (rank + 1) * local_batch; ++b) {
      std::mt19937_64 r(draws[static_cast<size_t>(b)].second);
      seqs.push_back(make_sequence(r, lead + row.rollout_steps, draws[static_cast<size_t>(b)].first,
                                   row.collision_weight));
      cloth.push_back(ClothTensors::build(seqs.back()->cloth(), config.physics, torch::kFloat32));
    }
    LossRow lead_row;  // not logged: the loss row is the loss steps'
    lead_row.rollout_steps = std::max(1, lead);
    for (int k = 0; k < lead; ++k) step(seqs, cloth, false, false, &lead_row);
    row.lead_steps = lead;
    for (int k = 0; k < row.rollout_steps; ++k) step(seqs, cloth, row.warmup, !row.warmup, &row);
    if (world_size > 1) {
      // The log row of the combined batch: each rank's terms are means over its share. (Rows of
      // warm-up iterations differ from a single process's: until the freeze each rank
      // normalises with the statistics of its own share; the parameters do not change then.)
      std::vector<double> sums(row.terms.begin(), row.terms.end());
      sums.push_back(row.total);
      sums.push_back(row.excess);
      sums.push_back(static_cast<double>(row.skipped_updates));
      sum_over_ranks(sums);
      const size_t nt = row.terms.size();
      for (size_t t = 0; t < nt; ++t) row.terms[t] = sums[t] / world_size;
      row.total = sums[nt] / world_size;
      row.excess = sums[nt + 1] / world_size;
      row.skipped_updates = static_cast<int>(sums[nt + 2] / world_size);
    }
    ++iteration;
    if (row.warmup && iteration >= config.warmup_iterations) {
      combine_normalizers();
      norm.freeze();
      log(fmt::format("normaliser statistics frozen after {} warm-up iterations", iteration));
    }
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    elapsed += row.seconds;
    history.push_back(row);
    return row;
  }

  double validation_excess(int sequences, std::uint64_t seed) {
    std::mt19937_64 r(seed);
    LossRow row;
    row.rollout_steps = 1;
    for (int done = 0; done < sequences;) {
      const int n = std::min(config.batch_size, sequences - done);
      std::vector<std::unique_ptr<Sequence>> seqs;
      std::vector<ClothTensors> cloth;
      for (int b = 0; b < n; ++b) {
        seqs.push_back(make_sequence(r, 1, false, config.collision.weight_at(iteration)));
      }
      LossRow part;
      part.rollout_steps = 1;
      step(seqs, cloth, false, false, &part);
      row.excess += part.excess * n;
      done += n;
    }
    return row.excess / sequences;
  }

  ModelData model(const std::string& purpose) const {
    std::map<std::string, std::string> meta{
        {"trainer.iteration", std::to_string(iteration)},
        {"trainer.config", config.to_yaml()},
        {"trainer.elapsed_seconds", fmt::format("{:.17g}", elapsed)},
        {"trainer.purpose", purpose}};
    return hood_cloth::export_model(net, norm, std::move(meta));
  }

  void save_checkpoint() const {
    if (rank != 0) return;  // rank 0 writes the output folder
    TensorFile f = model_to_tensors(model("checkpoint"));
    std::ostringstream rs;
    rs << rng;
    f.metadata["trainer.rng"] = rs.str();
    std::ostringstream os;
    torch::save(*optimizer, os);
    const std::string bytes = os.str();
    Tensor t;
    t.dtype = DType::kU8;
    t.shape = {static_cast<std::int64_t>(bytes.size())};
    t.bytes.assign(bytes.begin(), bytes.end());
    f.tensors[kOptimizerTensor] = std::move(t);
    write_safetensors(f, (out_dir / kCheckpoint).string());
  }

  void write_csv() const {
    if (rank != 0) return;
    std::string text = std::string(kCsvHeader) + "\n";
    for (const LossRow& r : history) text += csv_row(r) + "\n";
    write_file_atomically((out_dir / kCsv).string(), text);
  }

  void plot() const {
    if (rank != 0) return;
    std::vector<PlotPanel> panels(6);
    panels[0].title = "excess vs coasting (J)";
    panels[1].title = "stretch (J)";
    panels[2].title = "bend (J)";
    panels[3].title = "inertia (J)";
    panels[4].title = "collision (J)";
    panels[5].title = "friction (J)";
    const int term[6] = {-1,
                         IncrementalPotential::kStretch,
                         IncrementalPotential::kBend,
                         IncrementalPotential::kInertia,
                         IncrementalPotential::kCollision,
                         IncrementalPotential::kFriction};
    for (const LossRow& r : history) {
      if (r.warmup) continue;
      for (int p = 0; p < 6; ++p) {
        panels[p].x.push_back(static_cast<double>(r.iteration));
        panels[p].y.push_back(term[p] < 0 ? r.excess : r.terms[term[p]]);
      }
    }
    write_plot_png((out_dir / kPlot).string(), panels);
  }

  TrainResult run() {
    TrainResult result;
    result.start_iteration = iteration;
    if (rank == 0) {
      std::ofstream cfg(out_dir / "config.yaml");
      cfg << "# effective configuration of this run (hood_train)\n" << config.to_yaml();
    }
    log(fmt::format(
        "training {} -> {} iterations, batch {}, {} torch threads, output {}{}", iteration, target,
        config.batch_size, torch::get_num_threads(), out_dir.string(),
        world_size > 1 ? fmt::format(", {} processes ({} sequences each)", world_size, local_batch)
                       : std::string()));
    const auto start = std::chrono::steady_clock::now();
    auto window_start = start;
    std::int64_t window_iterations = 0;
    double rate = 0;  // iterations per second over the last log window
    while (iteration < target) {
      const LossRow row = iterate();
      result.rows.push_back(row);
      result.skipped_updates += row.skipped_updates;
      ++window_iterations;
      bool stop = options.stop_requested && options.stop_requested();
      if (world_size > 1) {
        // Any rank asked to stop: all stop after the same iteration (else the others would
        // wait for it in the next collective).
        std::vector<double> flag{stop ? 1.0 : 0.0};
        sum_over_ranks(flag);
        stop = flag[0] > 0;
      }
      const bool last = iteration >= target || stop;
      if (iteration % config.log_every == 0 || last) {
        const auto now = std::chrono::steady_clock::now();
        const double window = std::chrono::duration<double>(now - window_start).count();
        rate = window > 0 ? window_iterations / window : 0;
        window_start = now;
        window_iterations = 0;
        log(fmt::format(
            "it {}/{} {:.3f} it/s ETA {} | rollout {}{} lr {:.2e} w_coll {:.2e} |g| {:.3g}{} | "
            "excess {:+.4e} J | stretch {:.4e} bend {:.4e} gravity {:+.4e} inertia {:.4e} "
            "collision {:.4e} friction {:.4e}{}",
            iteration, target, rate, duration(rate > 0 ? (target - iteration) / rate : -1),
            row.rollout_steps,
            row.lead_steps > 0 ? fmt::format(" after {} network steps", row.lead_steps) : "",
            row.learning_rate, row.collision_weight, row.grad_norm, row.warmup ? " (warm-up)" : "",
            row.excess, row.terms[0], row.terms[1], row.terms[2], row.terms[3], row.terms[4],
            row.terms[5],
            result.skipped_updates > 0
                ? fmt::format(" | {} updates skipped (non-finite gradient)", result.skipped_updates)
                : std::string()));
        write_csv();
      }
      if (iteration % config.checkpoint_every == 0 && !last) {
        save_checkpoint();
        write_model(false);
      }
      if (iteration % config.plot_every == 0 && !last) plot();
      if (options.on_iteration) options.on_iteration(row, rate);
      if (stop) {
        log(fmt::format("stop requested at iteration {}", iteration));
        break;
      }
    }
    save_checkpoint();
    write_model(true);
    write_csv();
    plot();
    result.end_iteration = iteration;
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.iterations_per_second =
        result.seconds > 0 ? (result.end_iteration - result.start_iteration) / result.seconds : 0;
    log(fmt::format("done: {} iterations in {} ({:.3f} it/s), {} updates skipped; model {}",
                    result.end_iteration - result.start_iteration, duration(result.seconds),
                    result.iterations_per_second, result.skipped_updates,
                    (out_dir / kModel).string()));
    return result;
  }

  void write_model(bool final_model) const {
    if (rank != 0) return;
    save_model(model(final_model ? "final" : "intermediate"), (out_dir / kModel).string());
  }
};

Trainer::Trainer(const TrainConfig& config, const TrainOptions& options)
    : impl_(std::make_unique<Impl>(config, options)) {}
Trainer::~Trainer() = default;
LossRow Trainer::iterate() { return impl_->iterate(); }
TrainResult Trainer::run() { return impl_->run(); }
std::int64_t Trainer::iteration() const { return impl_->iteration; }
void Trainer::save_checkpoint() const { impl_->save_checkpoint(); }
void Trainer::export_model(const std::string& path) const {
  save_model(impl_->model("export"), path);
}
double Trainer::validation_excess(int sequences, std::uint64_t seed) {
  return impl_->validation_excess(sequences, seed);
}

}  // namespace hood_cloth
