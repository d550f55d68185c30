#!/usr/bin/env bash
# The main job on the bundled default scene: installs what it needs (apt), builds, and simulates
# the default garment on the default body motion with the Newton reference solver, writing a bag
# of garment meshes and a JSON summary under out/. HOOD_FRAMES (default 60, i.e. the first 2 s of
# the motion; 0 = all of it) limits the input frames: the reference solver takes seconds per step.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bash "${here}/install_deps.sh"
source "${here}/env.sh"
bash "${here}/build.sh"
out=${HOOD_OUT:-${HOOD_REPO}/out}
mkdir -p "${out}"
"${HOOD_WS}/devel/lib/hood_cloth/hood_sim" "${HOOD_REPO}/config/scenes/default.yaml" \
  --output "${out}/default.bag" --summary "${out}/default_summary.json" \
  --max-frames "${HOOD_FRAMES:-60}" "$@"
echo "Look at: ${out}/default.bag (rosbag info / rviz), ${out}/default_summary.json"
