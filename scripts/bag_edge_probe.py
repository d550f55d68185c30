#!/usr/bin/python3
"""One edge of a garment bag over a range of steps: its length, how far each of its vertices
moved in the step, and the garment's vertices with the largest change of velocity in the step
(x_k - 2 x_{k-1} + x_{k-2}). For a failure the stress suite (hood_stress --bag) or hood_sim wrote.

    scripts/bag_edge_probe.py BAG V0 V1 FIRST LAST [GARMENT]

Steps are the bag's messages of GARMENT (default: the first garment), counted from 1, as in the
steps CSV. Needs Debian's python3-rosbag (/usr/bin/python3).
"""
import math
import sys

import rosbag


def main(argv):
    if len(argv) not in (6, 7):
        sys.exit(__doc__)
    path, v0, v1, first, last = argv[1], int(argv[2]), int(argv[3]), int(argv[4]), int(argv[5])
    garment = argv[6] if len(argv) == 7 else None
    if first < 3 or last < first:
        sys.exit("bag_edge_probe: need 3 <= FIRST <= LAST (a change of velocity needs two steps before)")
    frames = []
    with rosbag.Bag(path) as bag:
        for _, msg, _ in bag.read_messages():
            garment = garment or msg.garment_name
            if msg.garment_name == garment:
                frames.append([(p.x, p.y, p.z) for p in msg.vertices])
    if len(frames) < last:
        sys.exit(f"bag_edge_probe: {path}: {len(frames)} steps of {garment}, asked for {last}")
    if not (0 <= v0 < len(frames[0]) and 0 <= v1 < len(frames[0])):
        sys.exit(f"bag_edge_probe: {garment} has {len(frames[0])} vertices")

    def dist(a, b):
        return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))

    rest = dist(frames[0][v0], frames[0][v1])
    print(f"{garment}, edge {v0}-{v1} ({1e3 * rest:.2f} mm in the first step)")
    print("step, edge mm, v0 moved mm, v1 moved mm, largest change of velocity (vertex: mm per step)")
    for k in range(first, last + 1):
        x, xp, xpp = frames[k - 1], frames[k - 2], frames[k - 3]
        kick = sorted(((dist([a - 2 * b + c for a, b, c in zip(x[v], xp[v], xpp[v])], (0, 0, 0)), v)
                       for v in range(len(x))), reverse=True)[:4]
        print(f"{k}, {1e3 * dist(x[v0], x[v1]):.2f}, {1e3 * dist(x[v0], xp[v0]):.1f}, "
              f"{1e3 * dist(x[v1], xp[v1]):.1f}, " + ", ".join(f"{v}: {1e3 * a:.1f}" for a, v in kick))


if __name__ == "__main__":
    main(sys.argv)
