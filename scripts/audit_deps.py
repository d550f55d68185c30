#!/usr/bin/env python3
"""Which entries of scripts/install_deps.sh are needed, measured rather than guessed.

Two measurements, combined by `report`:

1. `simulate ROOT OUT.json` (root; ROOT a bare `debootstrap --variant=minbase bookworm` root with
   the host's apt sources): apt's own resolver, run in ROOT without installing anything, gives the
   set of packages the full list installs and, for each entry P, the set the list without P
   installs. Their difference is what P alone brings in (its "exclusive closure"). An empty one
   means P is a Depends of other entries: dropping it from the list changes nothing.

2. `snapshot OUT.json` then any commands then `report`: the access time of every file of every
   installed package is recorded; the commands run (the README's two commands, the screenshot
   script...) with the root filesystem mounted `strictatime`, so each read of a file updates its
   atime; `report` counts, for each entry, the files of its own and of the rest of its exclusive
   closure that were read. An entry none of whose files was read and whose exclusive closure had
   no file read either is not used by those commands. Reads that every installed package gets
   (Python's egg-info scans, rospack's package.xml crawl, catkin's profile.d hooks) do not count.
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def listed_packages():
    """The entries of install_deps.sh, in order (the script prints them, installs nothing)."""
    out = subprocess.run(["bash", os.path.join(HERE, "install_deps.sh")],
                         env=dict(os.environ, HOOD_LIST_PACKAGES="1"),
                         check=True, capture_output=True, text=True).stdout
    return out.split()


def apt_installs(root, packages):
    """Packages `apt-get install -s --no-install-recommends PACKAGES` would install in ROOT."""
    cmd = ["chroot", root, "apt-get", "install", "-s", "-qq", "--no-install-recommends"]
    res = subprocess.run(cmd + packages, capture_output=True, text=True,
                         env={"PATH": "/usr/sbin:/usr/bin:/sbin:/bin", "LANG": "C"})
    if res.returncode != 0:
        sys.exit(f"audit_deps: apt-get -s failed in {root}: {res.stderr.strip()}")
    return sorted({line.split()[1] for line in res.stdout.splitlines() if line.startswith("Inst ")})


def simulate(args):
    listed = listed_packages()
    full = apt_installs(args.root, listed)
    exclusive = {}
    for i, p in enumerate(listed):
        without = set(apt_installs(args.root, listed[:i] + listed[i + 1:]))
        exclusive[p] = sorted(set(full) - without)
        print(f"{p}: {len(exclusive[p])} packages only through it", file=sys.stderr)
    json.dump({"root": args.root, "listed": listed, "full": full, "exclusive": exclusive},
              open(args.out, "w"), indent=1)


def dpkg_paths(package):
    """Every path dpkg lists for an installed package; empty if it is not installed."""
    res = subprocess.run(["dpkg-query", "-L", package], capture_output=True, text=True)
    return res.stdout.splitlines() if res.returncode == 0 else []


def package_files(package):
    """Regular files of an installed package, symlinks apart."""
    return [f for f in dpkg_paths(package) if os.path.isfile(f) and not os.path.islink(f)]


def snapshot(args):
    closures = json.load(open(args.closures))
    taken_ns = time.time_ns()
    atimes = {}
    for p in closures["full"]:
        for f in package_files(p):
            atimes[f] = os.stat(f).st_atime_ns
    json.dump({"taken_ns": taken_ns, "atime_ns": atimes}, open(args.out, "w"))
    print(f"audit_deps: {len(atimes)} files of {len(closures['full'])} packages recorded",
          file=sys.stderr)


# Files read for every installed package alike, whatever the commands need: Python's and
# rospack's crawls of every package's metadata, catkin's setup sourcing every profile.d hook.
CRAWLED = re.compile(r"\.(egg|dist)-info/|^/usr/share/doc/|^/etc/catkin/profile\.d/|/package\.xml$")
# Where a symlink is a command's name (run by that name, so its use is the target's).
COMMAND_DIRS = {"/usr/bin", "/usr/sbin", "/bin", "/sbin"}


def bytecode_read(source, since_ns):
    """Python imports a module from its __pycache__ (written by py3compile at install time, so
    not in dpkg's file list) and only stats the .py: whether a cached .pyc was read since."""
    if not source.endswith(".py"):
        return False
    stem = os.path.basename(source)[:-3]
    caches = glob.glob(os.path.join(os.path.dirname(source), "__pycache__", stem + ".*.pyc"))
    return any(os.stat(c).st_atime_ns > since_ns for c in caches)


def files_read(package, snapshot):
    """Files of PACKAGE read since the snapshot, crawled metadata apart. A .py counts when its
    .pyc was read; a command's symlink (pkg-config -> pkgconf) when its target was. Other
    symlinks do not count: a -dev package's libfoo.so points to the runtime library that any
    program loads, which says nothing of the -dev package."""
    if "by_real_path" not in snapshot:
        snapshot["by_real_path"] = {os.path.realpath(f): t for f, t in snapshot["atime_ns"].items()}
    before, since = snapshot["by_real_path"], snapshot["taken_ns"]
    read = []
    for f in dpkg_paths(package):
        real = os.path.realpath(f)
        if os.path.islink(f) and os.path.dirname(f) not in COMMAND_DIRS:
            continue
        if not os.path.isfile(real) or real not in before or CRAWLED.search(f):
            continue
        if os.stat(real).st_atime_ns != before[real] or bytecode_read(f, since):
            read.append(f)
    return read


def verdict(row):
    if row["own_read"]:
        return "used"
    if row["closure_read"]:
        return "used through its Depends"
    return "a Depends of other entries, not used itself" if not row["exclusive"] else "unused"


def report(args):
    closures = json.load(open(args.closures))
    tried = dict(t.split("=", 1) for t in args.tried)
    snapshot = json.load(open(args.snapshot))
    snapshot.setdefault("taken_ns", os.stat(args.snapshot).st_mtime_ns)  # older snapshots
    rows = []
    for p in closures["listed"]:
        own = files_read(p, snapshot)
        excl = closures["exclusive"][p]
        per_package = [files_read(q, snapshot) for q in excl if q != p]
        closure = [f for files in per_package for f in files]
        busiest = max(per_package, key=len, default=[])  # the example: its most-read Depends
        row = {"package": p, "exclusive": excl, "own_read": len(own), "closure_read": len(closure),
               "example": (own or busiest or [None])[0]}
        row["verdict"] = verdict(row)
        if row["verdict"] == "unused" and p in tried:
            row["verdict"] = f"no file read, but tried out of the list it fails: {tried[p]}"
        rows.append(row)
    json.dump(rows, open(args.out + ".json", "w"), indent=1)
    with open(args.out + ".md", "w") as md:
        md.write("| entry | packages only it brings in | its files read | their files read "
                 "| example | verdict |\n|---|---|---|---|---|---|\n")
        for r in rows:
            example = f"`{r['example']}`" if r["example"] else "-"
            md.write(f"| {r['package']} | {len(r['exclusive'])} | {r['own_read']} | "
                     f"{r['closure_read']} | {example} | {r['verdict']} |\n")
    verdicts = {}
    for r in rows:
        verdicts.setdefault(r["verdict"], []).append(r["package"])
    for v, names in verdicts.items():
        print(f"audit_deps: {v}: {len(names)} {' '.join(names) if not v.startswith('used') else ''}")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="exclusive closures from apt in a bare root")
    s.add_argument("root")
    s.add_argument("out")
    s.set_defaults(run=simulate)
    s = sub.add_parser("snapshot", help="record the atimes of every installed package's files")
    s.add_argument("closures")
    s.add_argument("out")
    s.set_defaults(run=snapshot)
    s = sub.add_parser("report", help="files read since the snapshot, per entry")
    s.add_argument("closures")
    s.add_argument("snapshot")
    s.add_argument("out", help="prefix: writes OUT.json and OUT.md")
    s.add_argument("--tried", action="append", default=[], metavar="PACKAGE=RESULT",
                   help="what leaving PACKAGE out did in the bare root (existence checks, such "
                        "as CMake's find_path, leave no atime)")
    s.set_defaults(run=report)
    args = ap.parse_args()
    args.run(args)


if __name__ == "__main__":
    main()
