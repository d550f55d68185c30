// cloth_node: live garment simulation (see include/hood_cloth/ros/cloth_node.h).
#include <ros/ros.h>

#include <exception>

#include "hood_cloth/ros/cloth_node.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "cloth_node");
  // Outlive the node: destroying the last handle shuts ROS (and its logging) down, which would
  // swallow the start-up error below.
  ros::NodeHandle nh, pnh("~");
  try {
    hood_cloth::ClothNode node(nh, pnh, ros::this_node::getName());
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("%s: %s", ros::this_node::getName().c_str(), e.what());
    return 1;
  }
  return 0;
}
