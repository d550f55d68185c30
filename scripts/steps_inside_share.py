#!/usr/bin/env python3
"""Summarises hood_sim / hood_stress steps CSVs (--steps-csv) of one garment: the largest share
of its vertices inside the body in any step (hood_eval's acceptance measure), the mean share,
the steps over 2%, the deepest free vertex, the fallback guard's replacements, the contacts the
refresh added and the largest stretch.

    scripts/steps_inside_share.py VERTICES STEPS.csv [STEPS.csv ...]
"""
import csv
import sys


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    vertices = int(argv[1])
    for path in argv[2:]:
        rows = list(csv.DictReader(open(path)))
        inside = [int(r["inside_vertices"]) for r in rows]
        if not rows or min(inside) < 0:
            sys.exit(f"steps_inside_share: {path}: no rows, or steps without a body")
        print(f"{path}: {len(rows)} steps; worst step {max(inside)} inside "
              f"({100 * max(inside) / vertices:.2f}%), mean {100 * sum(inside) / len(rows) / vertices:.3f}%, "
              f"{sum(1 for i in inside if i > 0.02 * vertices)} steps over 2%; "
              f"deepest free vertex {max(float(r['max_free_penetration_mm']) for r in rows):.2f} mm; "
              f"{sum(int(r['fallback']) for r in rows)} fallback steps; "
              f"{sum(int(r['contacts_added']) for r in rows)} contacts added; "
              f"largest stretch {100 * max(float(r['max_stretch']) for r in rows):.1f}%")


if __name__ == "__main__":
    main(sys.argv)
