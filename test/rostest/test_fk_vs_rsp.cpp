// Publishes mannequin joint states, lets robot_state_publisher publish the links on tf, and checks
// every link transform against the core's BodyModel::link_poses().
#include <gtest/gtest.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/transform_listener.h>

#include <random>

#include "hood_cloth/body/body_model.h"

namespace hood_cloth {
namespace {

TEST(ForwardKinematics, MatchesRobotStatePublisher) {
  ros::NodeHandle nh;
  std::string urdf;
  ASSERT_TRUE(nh.getParam("robot_description", urdf));
  BodyLoadOptions options;
  options.package_paths["hood_cloth"] = ros::package::getPath("hood_cloth");
  const BodyModel body = BodyModel::from_urdf_string(urdf, "", "robot_description", options);
  ASSERT_GE(body.link_names().size(), 14u);

  // A deterministic, non-trivial pose within the joint limits.
  std::mt19937 rng(7);
  Eigen::VectorXd q(static_cast<Eigen::Index>(body.joints().size()));
  sensor_msgs::JointState js;
  for (size_t j = 0; j < body.joints().size(); ++j) {
    const auto& joint = body.joints()[j];
    const double lo = std::isfinite(joint.lower) ? joint.lower : -3.0;
    const double hi = std::isfinite(joint.upper) ? joint.upper : 3.0;
    q[static_cast<Eigen::Index>(j)] = std::uniform_real_distribution<double>(lo, hi)(rng);
    js.name.push_back(joint.name);
    js.position.push_back(q[static_cast<Eigen::Index>(j)]);
  }
  const auto poses = body.link_poses(q, Isometry::Identity());

  ros::Publisher pub = nh.advertise<sensor_msgs::JointState>("joint_states", 1, true);
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  const ros::Time deadline = ros::Time::now() + ros::Duration(20.0);
  size_t checked = 0;
  while (ros::ok() && ros::Time::now() < deadline && checked < body.link_names().size()) {
    js.header.stamp = ros::Time::now();
    pub.publish(js);
    ros::Duration(0.1).sleep();
    checked = 0;
    for (size_t l = 0; l < body.link_names().size(); ++l) {
      const auto& link = body.link_names()[l];
      if (!buffer.canTransform(body.root_link(), link, ros::Time(0))) break;
      ++checked;
    }
  }
  ASSERT_EQ(checked, body.link_names().size())
      << "robot_state_publisher did not publish every link";
  // Let the latest joint state propagate, then compare every link.
  ros::Duration(0.3).sleep();
  for (size_t l = 0; l < body.link_names().size(); ++l) {
    const auto& link = body.link_names()[l];
    const Isometry rsp =
        tf2::transformToEigen(buffer.lookupTransform(body.root_link(), link, ros::Time(0)));
    EXPECT_TRUE(rsp.isApprox(poses[l], 1e-6)) << link << "\nrobot_state_publisher:\n"
                                              << rsp.matrix() << "\nhood_cloth:\n"
                                              << poses[l].matrix();
  }
}

}  // namespace
}  // namespace hood_cloth

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_fk_vs_rsp");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
