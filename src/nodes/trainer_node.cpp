// trainer_node: self-supervised training from ROS parameters
// (include/hood_cloth/ros/trainer_node.h).
#include <ros/ros.h>

#include <exception>

#include "hood_cloth/ros/trainer_node.h"
#include "hood_cloth/train/torch_runtime.h"

int main(int argc, char** argv) {
  hood_cloth::reexec_with_passive_openmp(argv);
  ros::init(argc, argv, "trainer_node");
  ros::NodeHandle nh, pnh("~");
  try {
    hood_cloth::TrainerNode node(nh, pnh);
    node.run();
  } catch (const std::exception& e) {
    ROS_FATAL("%s: %s", ros::this_node::getName().c_str(), e.what());
    return 1;
  }
  return 0;
}
