// Data-parallel training with the real hood_train executable over c10d/Gloo on localhost: two
// processes of one sequence each end with the parameters of one process with the combined batch
// of two, a run resumed by two processes from a one-process checkpoint matches the
// uninterrupted run, and ranks that disagree or a batch that does not divide fail clearly.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../common/process.h"
#include "../common/temp_dir.h"
#include "hood_cloth/model/model_file.h"
#include "hood_cloth/train/distributed.h"
#include "hood_cloth/train/train_config.h"

namespace hood_cloth {
namespace {

const std::string kHoodTrain = std::string(HOOD_BINARY_DIR) + "/lib/hood_cloth/hood_train";

// A config that trains in seconds (small garments, a tiny network), warm-up included so the
// normaliser statistics are combined across ranks too. No settling starts: a warm-up of settling
// steps only would see no velocity and no acceleration, and train from a degenerate scale.
constexpr const char* kTinyConfig = R"(
network: {latent_size: 16, mlp_hidden_layers: 1, schedule: "f,c0|d:c0,c1|u:f,c0"}
data: {garments: [cape, towel], settle_probability: 0.0}
training:
  iterations: 8
  batch_size: 2
  warmup_iterations: 2
  learning_rate: 2.0e-3
  threads: 1
  checkpoint_every: 1000
  log_every: 1000
  plot_every: 1000
  rollout: {increase_every: 4, max_steps: 2}
  collision_weight: {ramp_start: 0, ramp_iterations: 1}
)";

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    close(fd);
    return 29500;
  }
  close(fd);
  return ntohs(addr.sin_port);
}

pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  return testing::spawn(kHoodTrain, args, log);
}
using testing::slurp;
using testing::wait_exit;

std::string rank_log(const std::string& dir, int rank) {
  return dir + ".rank" + std::to_string(rank) + ".log";
}

// Runs one job of `world` processes into `dir` up to `iterations`; every rank must exit 0.
void train(const std::string& config, const std::string& dir, int world, int iterations) {
  const int port = free_port();
  std::vector<pid_t> pids;
  for (int r = 0; r < world; ++r) {
    std::vector<std::string> args{"--config", config,         "--output-dir",
                                  dir,        "--iterations", std::to_string(iterations)};
    if (world > 1) {
      for (const std::string& a :
           {std::string("--world-size"), std::to_string(world), std::string("--rank"),
            std::to_string(r), std::string("--master-port"), std::to_string(port)}) {
        args.push_back(a);
      }
    }
    pids.push_back(spawn(args, rank_log(dir, r)));
  }
  for (int r = 0; r < world; ++r) {
    EXPECT_EQ(wait_exit(pids[static_cast<size_t>(r)]), 0)
        << "rank " << r << " of " << world << ":\n"
        << slurp(rank_log(dir, r));
  }
}

// Largest |a - b| over every parameter, relative to the largest |a|.
double relative_difference(const ModelData& a, const ModelData& b) {
  double diff = 0, scale = 0;
  for (const auto& [name, ta] : a.parameters) {
    const Tensor& tb = b.parameters.at(name);
    const auto* x = reinterpret_cast<const float*>(ta.bytes.data());
    const auto* y = reinterpret_cast<const float*>(tb.bytes.data());
    for (std::int64_t i = 0; i < ta.numel(); ++i) {
      diff = std::max(diff, static_cast<double>(std::abs(x[i] - y[i])));
      scale = std::max(scale, static_cast<double>(std::abs(x[i])));
    }
  }
  return scale > 0 ? diff / scale : diff;
}

// The `total` column of a hood_train log.csv, one value per row.
std::vector<double> total_losses(const std::string& csv_path) {
  std::istringstream in(slurp(csv_path));
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> totals;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string cell;
    for (int k = 0; k < 5; ++k) std::getline(row, cell, ',');  // column 4: total
    totals.push_back(std::stod(cell));
  }
  return totals;
}

TEST(Distributed, TwoProcessesMatchOneWithTheCombinedBatchAndResumeAcrossCounts) {
  testing::TempDir dir;
  const std::string config = dir.write("tiny.yaml", kTinyConfig);
  const std::string one = dir.file("one"), two = dir.file("two"), mixed = dir.file("mixed");
  train(config, one, 1, 8);
  train(config, two, 2, 8);
  const ModelData m1 = load_model(one + "/model.safetensors");
  const ModelData m2 = load_model(two + "/model.safetensors");
  EXPECT_EQ(m2.metadata.at("trainer.iteration"), "8");
  // The same batches through the same parameters: the losses of the first updates (rows 2-4,
  // after the 2 warm-up iterations) agree to float rounding (measured: 2e-8 relative). A rank's
  // gradient lost, or a sequence drawn differently, shows here.
  const std::vector<double> loss1 = total_losses(one + "/log.csv");
  const std::vector<double> loss2 = total_losses(two + "/log.csv");
  ASSERT_EQ(loss1.size(), 8u);
  ASSERT_EQ(loss2.size(), 8u);
  for (size_t it = 2; it <= 4; ++it) {
    EXPECT_NEAR(loss2[it], loss1[it], 1e-6 * std::abs(loss1[it])) << "iteration " << it;
  }
  // The parameters agree to a few Adam steps, not to rounding: Adam moves every parameter by
  // about the learning rate per update whatever its gradient's size, so one whose gradient is
  // rounding-sized can step either way (the gradients are summed in another order, and the
  // warm-up's normaliser sums are added across ranks). Measured after 6 updates at a learning
  // rate of 2e-3: 1.7e-4 to 6.1e-4 of the largest parameter (3e-7 with the towel's earlier
  // 4-vertex pin sets, whose batches happened to have no such gradients).
  const double d12 = relative_difference(m1, m2);
  EXPECT_LT(d12, 3e-3) << "2 processes vs 1, relative parameter difference";
  // The combined normaliser statistics are those of the single process.
  EXPECT_NEAR(m2.normalizers.node.count(), m1.normalizers.node.count(), 0.5);
  // Rank 0 alone wrote the log: one header and 8 rows.
  const std::string csv = slurp(two + "/log.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);
  EXPECT_EQ(slurp(rank_log(two, 1)).find("[hood_train]"), std::string::npos);  // rank 1 is quiet

  // 1 process to iteration 5, then 2 processes resume to 8: as the uninterrupted run.
  train(config, mixed, 1, 5);
  train(config, mixed, 2, 8);
  const ModelData m3 = load_model(mixed + "/model.safetensors");
  EXPECT_EQ(m3.metadata.at("trainer.iteration"), "8");
  EXPECT_LT(relative_difference(m1, m3), 1e-5) << "resumed on 2 processes vs uninterrupted";
  std::printf(
      "relative parameter difference after 8 iterations: 2 processes %.3g, resumed on 2 "
      "processes %.3g\n",
      d12, relative_difference(m1, m3));
}

TEST(Distributed, RanksThatDisagreeOrABatchThatDoesNotDivideFailClearly) {
  testing::TempDir dir;
  const std::string config = dir.write("tiny.yaml", kTinyConfig);
  // Rank 0 resumes from a checkpoint, rank 1 (another folder) has none.
  const std::string a = dir.file("a"), b = dir.file("b");
  train(config, a, 1, 3);
  const int port = free_port();
  const pid_t r0 =
      spawn({"--config", config, "--output-dir", a, "--iterations", "6", "--world-size", "2",
             "--rank", "0", "--master-port", std::to_string(port)},
            rank_log(a, 0));
  const pid_t r1 =
      spawn({"--config", config, "--output-dir", b, "--iterations", "6", "--world-size", "2",
             "--rank", "1", "--master-port", std::to_string(port)},
            rank_log(b, 1));
  EXPECT_NE(wait_exit(r0), 0);
  EXPECT_NE(wait_exit(r1), 0);
  EXPECT_NE(slurp(rank_log(b, 1)).find("ranks disagree"), std::string::npos)
      << slurp(rank_log(b, 1));
  // A combined batch of 2 over 3 processes: refused before any rendezvous.
  const pid_t bad =
      spawn({"--config", config, "--output-dir", dir.file("c"), "--world-size", "3", "--rank", "1"},
            dir.file("c.log"));
  EXPECT_NE(wait_exit(bad), 0);
  EXPECT_NE(slurp(dir.file("c.log")).find("does not divide by the world size 3"), std::string::npos)
      << slurp(dir.file("c.log"));
  // Options are checked before any socket is opened.
  DistributedOptions o;
  o.world_size = 2;
  o.rank = 2;
  EXPECT_THROW(o.validate(), TrainError);
  o.rank = 0;
  o.master_port = 70000;
  EXPECT_THROW(o.validate(), TrainError);
}

}  // namespace
}  // namespace hood_cloth
