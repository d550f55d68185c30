#!/usr/bin/env bash
# Screenshot of the live demo in rviz under a virtual X server (Xvfb): roslaunch demo.launch
# (robot_state_publisher, the looping motion bag, cloth_node, rviz with rviz/demo.rviz), a wait of
# HOOD_SHOT_WAIT seconds of wall time into the motion, then the whole screen to a PNG.
#   bash scripts/rviz_screenshot.sh [OUT.png] [extra roslaunch args, e.g. params:=...]
# Builds first when needed; default output rviz/demo.png.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "${here}/env.sh"
out=$(realpath -m "${1:-${HOOD_REPO}/rviz/demo.png}")
shift || true
wait_s=${HOOD_SHOT_WAIT:-40}
[ -x "${HOOD_WS}/devel/lib/hood_cloth/cloth_node" ] || bash "${here}/build.sh"
set +u  # catkin's setup scripts read unset variables
source "${HOOD_WS}/devel/setup.bash"
set -u

display=:${HOOD_SHOT_DISPLAY:-97}
port=${HOOD_SHOT_PORT:-11397}  # its own master: does not disturb a running roscore
export DISPLAY=${display} ROS_MASTER_URI=http://localhost:${port}
export LIBGL_ALWAYS_SOFTWARE=1  # Mesa's llvmpipe: rviz needs OpenGL, Xvfb has no GPU
Xvfb "${display}" -screen 0 1200x850x24 -nolisten tcp >/dev/null 2>&1 &
xvfb=$!
roslaunch -p "${port}" hood_cloth demo.launch "$@" >"${ROS_HOME}/rviz_screenshot.log" 2>&1 &
launch=$!
cleanup() {
  kill -INT "${launch}" 2>/dev/null || true
  wait "${launch}" 2>/dev/null || true
  kill "${xvfb}" 2>/dev/null || true
}
trap cleanup EXIT
echo "rviz_screenshot: waiting ${wait_s} s for the demo (log: ${ROS_HOME}/rviz_screenshot.log)"
sleep "${wait_s}"
kill -0 "${launch}" 2>/dev/null || { echo "rviz_screenshot: roslaunch exited early" >&2; exit 1; }
tmp=$(mktemp --suffix=.xwd)
xwd -root -silent -display "${display}" >"${tmp}"
xwdtopnm "${tmp}" 2>/dev/null | pnmtopng >"${out}.partial"
mv "${out}.partial" "${out}"
rm -f "${tmp}"
echo "rviz_screenshot: wrote ${out}"
