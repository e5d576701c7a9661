#!/usr/bin/python3
"""Plots of a granmix sweep: K, C*, N_B/N_A, nu*, p and nu_c against beta (the paper's
figures 4, 5, 7, 10, 11), written as PNG files into DIR/figures/.

usage: /usr/bin/python3 scripts/plot_sweep.py DIR   (DIR holds the sweep's states.csv)
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_rows(path):
    with open(path) as f:
        rows = []
        for r in csv.DictReader(f):
            out = {}
            for k, v in r.items():
                try:
                    out[k] = float(v) if v != "" else math.nan
                except ValueError:
                    out[k] = v
            rows.append(out)
    return rows


def by_nu(rows):
    groups = {}
    for r in rows:
        groups.setdefault(round(r["nu"], 4), []).append(r)
    for g in groups.values():
        g.sort(key=lambda r: (r["beta"], r.get("seed", 0)))
    return dict(sorted(groups.items()))


def panel(ax, groups, key, ylabel, transform=None):
    cmap = plt.get_cmap("viridis")
    for i, (nu, g) in enumerate(groups.items()):
        x = [r["beta"] for r in g]
        y = [transform(r) if transform else r.get(key, math.nan) for r in g]
        ax.plot(x, y, "o-", color=cmap(i / max(1, len(groups) - 1)), label=f"nu={nu:.2f}", ms=4)
    ax.set_xlabel("beta = N_B_total/(N_A_total+N_B_total)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = sys.argv[1]
    rows = read_rows(os.path.join(d, "states.csv"))
    if not rows:
        sys.exit(f"{d}/states.csv has no rows")
    groups = by_nu(rows)
    out = os.path.join(d, "figures")
    os.makedirs(out, exist_ok=True)
    fig, axes = plt.subplots(2, 3, figsize=(14, 8))
    panel(axes[0, 0], groups, "K", "K = (2 r_A/k) nu dP/dnu")
    for i, (nu, g) in enumerate(groups.items()):
        kb1 = [r.get("K_beta1", math.nan) for r in g if not math.isnan(r.get("K_beta1", math.nan))]
        if kb1:
            axes[0, 0].plot([1.0], [sum(kb1) / len(kb1)], "<", color=plt.get_cmap("viridis")(i / max(1, len(groups) - 1)))
    panel(axes[0, 1], groups, "C_star", "C* (non-rattlers)")
    panel(axes[0, 2], groups, None, "N_B/N_A (non-rattlers)", lambda r: r["N_B"] / max(1.0, r["N_A"]))
    panel(axes[1, 0], groups, "nu_star", "nu* (non-rattlers)")
    panel(axes[1, 1], groups, "p", "p = 2<r>P/k")
    axes[1, 1].set_yscale("log")
    # nu_c per mixture with the paper's linear fit (Eq. nuceqn)
    seen = {}
    for r in rows:
        seen[(r["beta"], r.get("seed", 0))] = r["nu_c"]
    bx = [b for (b, _s) in seen]
    ax = axes[1, 2]
    ax.plot(bx, list(seen.values()), "ks", ms=4, label="granmix")
    bmin = 0.05 / 1.05
    xs = [bmin + (1 - bmin) * i / 50 for i in range(51)]
    ax.plot(xs, [0.646 + (0.682 - 0.646) * (x - bmin) / (1 - bmin) for x in xs], "r--", label="paper fit")
    ax.set_xlabel("beta")
    ax.set_ylabel("nu_c")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"granmix sweep: {d}")
    fig.tight_layout()
    path = os.path.join(out, "sweep.png")
    fig.savefig(path, dpi=110)
    print(path)


if __name__ == "__main__":
    main()
