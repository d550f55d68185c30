#!/bin/bash
# hood_sim runs of the network solver with and without solver.line_search, as the node runs it
# (fallback guard on, 1 engine thread): for each scene and model a copy of the scene file in its
# own folder with only its solver: line changed, removed afterwards.
#   bash bench/results/line_search/run.sh OUTDIR [FRAMES]     (from a built workspace, .ws/)
# MODELS="a b" picks the models/ folders (default: default default_relaxed_jacobi_3), LS="false"
# the line-search settings (default: false true); a run whose summary is in OUTDIR is skipped.
set -eu
out=$(realpath -m "$1"); n=${2:-300}
cd "$(dirname "$0")/../../.."
export ROS_HOME=${ROS_HOME:-/tmp/roshome} ROS_PACKAGE_PATH=$PWD/.ws/src OPENBLAS_NUM_THREADS=1
mkdir -p "$out"
for scene in default skirt_cmu_walk; do
  for model in ${MODELS:-default default_relaxed_jacobi_3}; do
    for ls in ${LS:-false true}; do
      name=${scene}_${model}_ls_${ls}
      [ -s "$out/$name.json" ] && continue
      copy=config/scenes/.ls_${name}.yaml
      sed "s|^solver: .*|solver: {type: network, weights: package://hood_cloth/models/${model}/model.safetensors, threads: 1, line_search: ${ls}}|" \
          config/scenes/${scene}.yaml > "$copy"
      grep -q "line_search: ${ls}" "$copy"
      .ws/devel/lib/hood_cloth/hood_sim "$copy" -o "$out/$name.bag" -s "$out/$name.json" \
          --steps-csv "$out/$name.steps.csv" -n "$n" > "$out/$name.log" 2>&1 || echo "$name failed"
      rm -f "$copy"
      echo "$name done"
    done
  done
done
scripts/steps_inside_share.py 2526 "$out"/*.steps.csv
