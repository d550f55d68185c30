#!/usr/bin/env bash
# Issue 3's acceptance run: every default garment on every training motion (the towel on its
# gripper motion) with the Newton reference, whole motions, one hood_sim run each. Writes each
# run's JSON summary to $OUT (default bench/results/physics_acceptance/) and a table to
# $OUT/table.txt: NaN steps, deepest penetration, maximum edge stretch and compression, Newton
# iterations, and whether the run meets the bars (no NaN, <= 2 mm inside the body, < 20%
# stretch). The strain bar is on stretch, what the cloth's membrane resists; compression is
# listed beside it: edges shorten where the cloth buckles into folds finer than its mesh.
# GARMENTS, MOTIONS (space-separated names) and HOOD_FRAMES (0 = whole motion) narrow it.
# HOOD_SIM names another hood_sim binary. Run after scripts/build.sh. The skirt takes seconds per step: hours in all on one core.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "${here}/env.sh"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1  # one core per run: runs may go in parallel
out=${OUT:-${HOOD_REPO}/bench/results/physics_acceptance}
garments=${GARMENTS-"tube_top cape skirt towel"}  # GARMENTS= only re-tabulates
motions=${MOTIONS:-"walk_in_place arm_raises torso_twist bow side_stretch cmu_131_01_walk"}
sim="${HOOD_SIM:-${HOOD_WS}/devel/lib/hood_cloth/hood_sim}"  # HOOD_SIM: another build of it
tmp=$(mktemp -d)
trap 'rm -rf "${tmp}"' EXIT
mkdir -p "${out}"
for g in ${garments}; do
  if [ "${g}" = towel ]; then
    runs=("towel_grippers:")  # no body: the scene's own gripper motion
  else
    runs=()
    for m in ${motions}; do runs+=("${m}:${HOOD_REPO}/data/motions/train/${m}.bag"); done
  fi
  for run in "${runs[@]}"; do
    m=${run%%:*} bag=${run#*:}
    args=("${HOOD_REPO}/config/scenes/${g}.yaml" -o "${tmp}/${g}_${m}.bag"
      -s "${out}/${g}_${m}.json" --steps-csv "${out}/${g}_${m}.steps.csv" -n "${HOOD_FRAMES:-0}"
      --no-progress)
    [ -n "${bag}" ] && args+=(-m "${bag}")
    echo "== ${g} on ${m}" >&2
    "${sim}" "${args[@]}" >"${out}/${g}_${m}.log" 2>&1 || echo "   failed: see ${out}/${g}_${m}.log" >&2
  done
done
python3 - "${out}" <<'PY' | tee "${out}/table.txt"
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
print(f"{'garment':<9} {'motion':<16} {'steps':>5} {'NaN':>4} {'pen mm':>7} {'free mm':>7} {'stretch%':>8} "
      f"{'compr%':>6} {'iters':>5} {'uncvg':>5} {'ms/step':>8}  verdict")
for f in sorted(out.glob("*.json")):
    s = json.loads(f.read_text())
    for name, g in s["garments"].items():
        pen = 1e3 * g["max_penetration_m"]
        # The free vertices' (pinned ones follow their frames); summaries before it have none.
        free = f"{1e3 * g['max_free_penetration_m']:>7.2f}" if "max_free_penetration_m" in g else "      -"
        # Summaries older than the stretch/compression split only have |l/l_rest - 1|.
        stretch = 100 * g.get("max_edge_stretch", g["max_edge_strain"])
        compr = f"{100 * g['max_edge_compression']:>6.1f}" if "max_edge_compression" in g else "     -"
        ok = g["nan_steps"] == 0 and pen <= 2.0 and stretch < 20.0
        motion = pathlib.Path(s["motion"]).stem if s["motion"] else "towel_grippers"
        print(f"{name:<9} {motion:<16} {g['steps']:>5} {g['nan_steps']:>4} {pen:>7.2f} {free} "
              f"{stretch:>8.1f} {compr} {g['mean_newton_iterations']:>5.1f} "
              f"{g['unconverged_steps']:>5} {g['mean_step_ms']:>8.0f}  {'meets' if ok else 'FAILS'}")
PY
