# Sourced by the project's scripts: a clean, Debian-only environment for catkin and ROS.
# Debian's python3 must come first (a pyenv python breaks catkin's CMake configure).
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:${PATH}
HOOD_REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export HOOD_REPO
export HOOD_WS=${HOOD_WS:-${HOOD_REPO}/.ws}
export ROS_HOME=${ROS_HOME:-${HOOD_WS}/ros_home}
export ROS_LOG_DIR=${ROS_LOG_DIR:-${ROS_HOME}/log}
export ROS_HOSTNAME=${ROS_HOSTNAME:-localhost}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)}
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-$(nproc)}
mkdir -p "${ROS_HOME}" "${ROS_LOG_DIR}"
