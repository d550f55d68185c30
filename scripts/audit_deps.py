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
   atime; `report` lists, for each entry, the files of its exclusive closure that were read.
   An entry whose closure had no file read is not used by those commands.
"""
import argparse
import json
import os
import subprocess
import sys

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


def package_files(package):
    """Regular files of an installed package (dpkg -L), empty if it is not installed."""
    res = subprocess.run(["dpkg-query", "-L", package], capture_output=True, text=True)
    if res.returncode != 0:
        return []
    return [f for f in res.stdout.splitlines() if os.path.isfile(f) and not os.path.islink(f)]


def snapshot(args):
    closures = json.load(open(args.closures))
    atimes = {}
    for p in closures["full"]:
        for f in package_files(p):
            atimes[f] = os.stat(f).st_atime_ns
    json.dump({"atime_ns": atimes}, open(args.out, "w"))
    print(f"audit_deps: {len(atimes)} files of {len(closures['full'])} packages recorded",
          file=sys.stderr)


def report(args):
    closures = json.load(open(args.closures))
    before = json.load(open(args.snapshot))["atime_ns"]
    rows = []
    for p in closures["listed"]:
        excl = closures["exclusive"][p]
        read = []
        for q in excl:
            for f in package_files(q):
                if f in before and os.stat(f).st_atime_ns != before[f]:
                    read.append((q, f))
        rows.append({"package": p, "exclusive": excl, "read_files": len(read),
                     "example": read[0][1] if read else None})
    json.dump(rows, open(args.out + ".json", "w"), indent=1)
    with open(args.out + ".md", "w") as md:
        md.write("| entry | packages only it brings in | their files read | example |\n")
        md.write("|---|---|---|---|\n")
        for r in rows:
            verdict = ("(a Depends of other entries)" if not r["exclusive"] else
                       f"{len(r['exclusive'])}")
            md.write(f"| {r['package']} | {verdict} | {r['read_files']} | "
                     f"{'`' + r['example'] + '`' if r['example'] else '-'} |\n")
    unused = [r["package"] for r in rows if r["exclusive"] and r["read_files"] == 0]
    redundant = [r["package"] for r in rows if not r["exclusive"]]
    print(f"audit_deps: {len(rows)} entries; {len(redundant)} Depends of others: "
          f"{' '.join(redundant) or '-'}; {len(unused)} with nothing read: "
          f"{' '.join(unused) or '-'}")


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
    s.set_defaults(run=report)
    args = ap.parse_args()
    args.run(args)


if __name__ == "__main__":
    main()
