# Sourced by the workspace's setup.sh. Debian's nodelet loads plugins with ROS 2's pluginlib,
# which finds them through the ament resource index under AMENT_PREFIX_PATH (and /usr).
export AMENT_PREFIX_PATH="${CATKIN_ENV_HOOK_WORKSPACE}${AMENT_PREFIX_PATH:+:${AMENT_PREFIX_PATH}}"
