#!/usr/bin/python3
"""The jamming diagram's table from a sweep over (mixture.size_ratio, mixture.x_s) and seeds
(docs/study-jamming.md).

    /usr/bin/python3 scripts/jamming_diagram.py SWEEP_DIR --csv docs/data/jamming/diagram.csv
        [--bin build/release/granmix] [--threshold-a 0.5] [--threshold-b 0.5]

Runs `granmix transitions` on SWEEP_DIR/states.csv (the first transition where the large
particles' network fraction crosses threshold-a going down from the densest state, the second
where the small particles' crosses threshold-b; docs/analysis.md) and writes one row per (delta,
x_s, seed):
    delta, x_s, seed, n_l, n_s, phi_j1, phi_j2, phi_j1_star, phi_j2_star,
    small_jammed_fraction, k_j1, k_j2, g_j1, nu_c, states
k_j1 and g_j1 are K and G of the first state above phi_j1 (the loosest jammed state of the
run), k_j2 K of the first state above phi_j2: the moduli along the two lines at the resolution
of protocol.nu_states. A transition outside the states' range is empty.
"""
import argparse
import csv
import json
import os
import subprocess
import sys


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def above(rows, phi, col):
    """col of the lowest-nu row with nu > phi (nan when phi is nan or no such row)."""
    if phi != phi:
        return float("nan")
    cand = sorted((num(r["nu"]), r) for r in rows if num(r["nu"]) > phi)
    return num(cand[0][1].get(col)) if cand else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--bin", default="build/release/granmix")
    ap.add_argument("--threshold-a", default="0.5")
    ap.add_argument("--threshold-b", default="0.5")
    a = ap.parse_args()
    states = os.path.join(a.sweep, "states.csv")
    if not os.path.exists(states):
        sys.exit("jamming_diagram: no %s (run the sweep, or `granmix sweep ... --combine-only`)" % states)
    res = subprocess.run([a.bin, "transitions", states, "--threshold-a", a.threshold_a, "--threshold-b",
                          a.threshold_b], capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit("jamming_diagram: granmix transitions failed: " + res.stderr.strip())
    runs = json.loads(res.stdout)["runs"]
    with open(states, newline="") as f:
        table = list(csv.DictReader(f))
    out = []
    for t in runs:
        delta, xs, seed = num(t["size_ratio"]), num(t["x_s"]), int(num(t["seed"]))
        rows = [r for r in table if int(num(r["seed"])) == seed and abs(num(r["size_ratio"]) - delta) < 1e-9 and
                abs(num(r["x_s"]) - xs) < 1e-9]
        p1, p2 = num(t.get("phi_j1")), num(t.get("phi_j2"))
        out.append({"delta": delta, "x_s": xs, "seed": seed, "n_l": int(num(t["N_A_total"])),
                    "n_s": int(num(t["N_B_total"])), "phi_j1": p1, "phi_j2": p2,
                    "phi_j1_star": num(t.get("phi_j1_star")), "phi_j2_star": num(t.get("phi_j2_star")),
                    "small_jammed_fraction": num(t.get("small_jammed_fraction")),
                    "k_j1": above(rows, p1, "K"), "k_j2": above(rows, p2, "K"), "g_j1": above(rows, p1, "G"),
                    "nu_c": num(t.get("nu_c")), "states": len(rows)})
    out.sort(key=lambda r: (-r["delta"], r["x_s"], r["seed"]))
    cols = ["delta", "x_s", "seed", "n_l", "n_s", "phi_j1", "phi_j2", "phi_j1_star", "phi_j2_star",
            "small_jammed_fraction", "k_j1", "k_j2", "g_j1", "nu_c", "states"]
    os.makedirs(os.path.dirname(os.path.abspath(a.csv)), exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in out:
            w.writerow(["" if isinstance(r[c], float) and r[c] != r[c] else
                        ("%.6g" % r[c] if isinstance(r[c], float) else r[c]) for c in cols])
    for r in out:
        print("delta %.3g x_s %.3g seed %d: phi_j1 %.4f phi_j2 %.4f (star %.4f %.4f) small jammed %.3f K_j1 %.4g "
              "G_j1 %.4g" % (r["delta"], r["x_s"], r["seed"], r["phi_j1"], r["phi_j2"], r["phi_j1_star"],
                             r["phi_j2_star"], r["small_jammed_fraction"], r["k_j1"], r["g_j1"]))
    print("written", a.csv)


if __name__ == "__main__":
    main()
