// Client of trainer_node.test: one progress message per iteration, in order, with every loss
// term, then a model file that loads and matches the configured network.
#include <gtest/gtest.h>
#include <hood_cloth/TrainProgress.h>
#include <ros/ros.h>

#include <cmath>
#include <filesystem>
#include <mutex>
#include <vector>

#include "hood_cloth/model/model_file.h"

namespace hood_cloth {
namespace {

TEST(TrainerNode, PublishesProgressAndWritesTheModel) {
  ros::NodeHandle nh;
  std::mutex mutex;
  std::vector<TrainProgress> received;
  ros::Subscriber sub = nh.subscribe<TrainProgress>("/trainer_node/progress", 100,
                                                    [&](const TrainProgress::ConstPtr& msg) {
                                                      std::lock_guard<std::mutex> lock(mutex);
                                                      received.push_back(*msg);
                                                    });
  std::string out;
  ASSERT_TRUE(nh.getParam("/trainer_node/output_dir", out));
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(150);
  const auto done = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return !received.empty() && received.back().iteration == 6;
  };
  while (!done() && ros::WallTime::now() < deadline) ros::WallDuration(0.05).sleep();
  ASSERT_TRUE(done()) << "no progress message for iteration 6";

  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_EQ(received.size(), 6u);  // it waited for this subscriber, so none was missed
  for (size_t i = 0; i < received.size(); ++i) {
    const TrainProgress& p = received[i];
    EXPECT_EQ(p.iteration, static_cast<int64_t>(i + 1));
    EXPECT_EQ(p.iterations_total, 6);
    EXPECT_EQ(p.warmup, i < 2) << "warmup_iterations is 2";
    ASSERT_EQ(p.term_names.size(), 6u);
    ASSERT_EQ(p.terms.size(), 6u);
    EXPECT_EQ(p.term_names[0], "stretch");
    double sum = 0;
    for (double t : p.terms) {
      EXPECT_TRUE(std::isfinite(t));
      sum += t;
    }
    EXPECT_NEAR(p.total, sum, 1e-9 * std::max(1.0, std::abs(sum)));
    EXPECT_EQ(p.rollout_steps, 1);
    EXPECT_GT(p.seconds, 0);
    if (!p.warmup) {
      EXPECT_GT(p.grad_norm, 0);
    }
    EXPECT_EQ(p.skipped_updates, 0) << "every gradient of the tiny run is finite";
  }

  // The model is written after the last iteration's report.
  const std::string model = out + "/model.safetensors";
  while (ros::WallTime::now() < deadline &&
         !(std::filesystem::exists(out + "/log.csv") && std::filesystem::exists(model))) {
    ros::WallDuration(0.1).sleep();
  }
  ros::WallDuration(1.0).sleep();  // written atomically; give the rename a moment
  const ModelData loaded = load_model(model);
  EXPECT_EQ(loaded.config.latent_size, 8);
  EXPECT_TRUE(loaded.normalizers.output.frozen());
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_trainer_node");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
