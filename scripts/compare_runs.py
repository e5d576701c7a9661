#!/usr/bin/python3
"""Compares the states of runs: K, C*, p, nu_c per nu, as differences relative to a reference.

usage: /usr/bin/python3 scripts/compare_runs.py REF_DIR OTHER_DIR [OTHER_DIR ...]
Each DIR is a run directory (with states.csv). Prints one markdown table per other run.
"""
import csv
import os
import sys


def load(d):
    with open(os.path.join(d, "states.csv")) as f:
        return {round(float(r["nu"]), 4): r for r in csv.DictReader(f)}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    ref = load(sys.argv[1])
    keys = ["K", "K_linear", "C_star", "p", "nu_star", "nu_c"]
    for other in sys.argv[2:]:
        o = load(other)
        print(f"\n{other} against {sys.argv[1]} (relative difference, %)\n")
        print("| nu | " + " | ".join(keys) + " |")
        print("|---" * (len(keys) + 1) + "|")
        for nu in sorted(ref):
            if nu not in o:
                continue
            cells = []
            for k in keys:
                try:
                    a, b = float(ref[nu][k]), float(o[nu][k])
                    cells.append(f"{100 * (b - a) / a:+.2f}")
                except (KeyError, ValueError, ZeroDivisionError):
                    cells.append("")
            print(f"| {nu} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
