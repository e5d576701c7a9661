#!/usr/bin/python3
"""Wall time of every run of a sweep, by stage, from its run.json files.

    /usr/bin/python3 scripts/sweep_timing.py runs/paper [--csv docs/data/paper/timings.csv]

Prints one row per run (N_B, seed, r_B/r_A, particles, wall seconds of prepare, load+unload,
the relaxed states, total, and the CPU seconds where the run recorded them) and the sums. On a
shared machine the CPU time is the honest cost; wall time includes waiting for a core. A run that was interrupted and resumed records only the stages
its last process ran (its run.json says so: missing stages are shown as "-"); the total is then
a lower bound.
"""
import argparse
import csv
import glob
import json
import os
import re
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="sweep output directory (holds runs/nb*_seed*/run.json)")
    ap.add_argument("--csv", help="also write the table as CSV")
    a = ap.parse_args()
    rows = []
    for path in glob.glob(os.path.join(a.sweep, "runs", "nb*_seed*", "run.json")):
        m = re.search(r"nb(\d+)_seed(\d+)", path)
        with open(path) as f:
            j = json.load(f)
        t = j.get("timings_s", {})
        cpu = j.get("cpu_s")  # recorded by granmix builds from 2026-12-13 on; absent before
        cfg = j.get("config", "")
        na = int(re.search(r"n_a = (\d+)", cfg).group(1)) if "n_a =" in cfg else 1000
        phi = float(re.search(r"phi = ([0-9.eE+-]+)", cfg).group(1)) if "phi =" in cfg else 0.05
        nb = int(m.group(1))
        ratio = (phi * na / nb) ** (1 / 3)  # Eq. radiusratio: Phi = N_B r_B^3 / (N_A r_A^3)
        states = sum(v for k, v in t.items() if k.startswith("state_"))
        rows.append({"n_b": nb, "seed": int(m.group(2)), "r_ratio": ratio, "particles": na + nb,
                     "prepare_s": t.get("prepare_s"), "load_unload_s": t.get("load_unload_s"),
                     "states_s": states, "wall_s": j.get("wall_s"), "cpu_s": cpu,
                     "complete_record": "prepare_s" in t and "load_unload_s" in t})
    if not rows:
        sys.exit("no run.json under %s/runs" % a.sweep)
    rows.sort(key=lambda r: (r["n_b"], r["seed"]))
    fmt = lambda v: "-" if v is None else "%.0f" % v
    print("%9s %5s %8s %9s %9s %12s %8s %8s %8s" % ("N_B_total", "seed", "r_B/r_A", "N", "prepare", "load+unload", "states", "total", "CPU"))
    for r in rows:
        print("%9d %5d %8.4f %9d %9s %12s %8s %8s %8s%s" % (r["n_b"], r["seed"], r["r_ratio"], r["particles"], fmt(r["prepare_s"]),
              fmt(r["load_unload_s"]), fmt(r["states_s"]), fmt(r["wall_s"]), fmt(r["cpu_s"]),
              "" if r["complete_record"] else "  (resumed: lower bound)"))
    tot = sum(r["wall_s"] or 0 for r in rows)
    print("sum of run wall times: %.0f s = %.2f h (on 2 cores in parallel: about half)" % (tot, tot / 3600))
    if a.csv:
        with open(a.csv + ".tmp", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        os.replace(a.csv + ".tmp", a.csv)


if __name__ == "__main__":
    main()
