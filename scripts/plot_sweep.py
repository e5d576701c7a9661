#!/usr/bin/python3
"""Plots of a granmix sweep: K, C*, N_B/N_A, nu*, p and nu_c against beta (the paper's
figures 4, 5, 7, 10, 11), written as DIR/figures/sweep.png: six lettered panels, one line per
volume fraction nu (the legend under the panels), several seeds of a mixture averaged.

usage: /usr/bin/python3 scripts/plot_sweep.py DIR   (DIR holds the sweep's states.csv)
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator  # noqa: E402

BETA_MIN = 0.05 / 1.05  # Phi/(1 + Phi), r_B = r_A (Eq. betadefn with Phi = 5%)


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


def nominal_nu(r):
    nu = r.get("nu_nominal", math.nan)
    return round(r["nu"] if not isinstance(nu, float) or math.isnan(nu) else nu, 4)


def by_nu(rows):
    groups = {}
    for r in rows:
        groups.setdefault(nominal_nu(r), []).append(r)
    return dict(sorted(groups.items()))


def seed_means(g, value):
    """(beta, mean of value over the seeds of each mixture), sorted by beta; NaN left out."""
    acc = {}
    for r in g:
        y = value(r)
        if isinstance(y, float) and not math.isnan(y):
            acc.setdefault(r["N_B_total"], []).append((r["beta"], y))
    pts = sorted((sum(b for b, _ in v) / len(v), sum(y for _, y in v) / len(v)) for v in acc.values())
    return [p[0] for p in pts], [p[1] for p in pts]


def colour(i, n):
    return plt.get_cmap("viridis")(0.05 + 0.85 * (i / max(1, n - 1)))


def panel(ax, groups, value, ylabel, letter, title):
    for i, (nu, g) in enumerate(groups.items()):
        x, y = seed_means(g, value)
        ax.plot(x, y, "o-", color=colour(i, len(groups)), label=f"{nu:.2f}", ms=4, lw=1.2)
    ax.set_xlabel("fraction of fines $\\beta = N_B^T/(N_A^T+N_B^T)$")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    letter_panel(ax, letter, title)


def letter_panel(ax, letter, title):
    ax.set_title(f"({letter}) {title}", loc="left", fontsize=11)


def col(name):
    return lambda r: r.get(name, math.nan)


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
    fig, axes = plt.subplots(2, 3, figsize=(15, 9))
    ax = axes[0, 0]
    panel(ax, groups, col("K"), "$K = (2r_A/k)\\,\\nu\\,dP/d\\nu$", "a", "bulk modulus (dimensionless)")
    for i, (nu, g) in enumerate(groups.items()):
        kb1 = [r.get("K_beta1", math.nan) for r in g if not math.isnan(r.get("K_beta1", math.nan))]
        if kb1:
            ax.plot([1.0], [sum(kb1) / len(kb1)], "<", ms=7, color=colour(i, len(groups)))
    ax.legend([plt.Line2D([], [], marker="<", color="gray", ls="none")], ["fines removed ($\\beta = 1$)"],
              fontsize=8, loc="lower left")
    panel(axes[0, 1], groups, col("C_star"), "$C^*$", "b", "coordination number of the non-rattlers")
    panel(axes[0, 2], groups, lambda r: r["N_B"] / max(1.0, r["N_A"]),
          "$N_B/N_A$", "c", "non-rattler fines per non-rattler coarse particle")
    axes[0, 2].set_yscale("log")
    panel(axes[1, 0], groups, col("nu_star"), "$\\nu^*$", "d", "volume fraction of the non-rattlers")
    # p spans a decade and more over nu: log scale with labelled 1-2-5 ticks
    ax = axes[1, 1]
    panel(ax, groups, col("p"), "$p = 2\\langle r\\rangle P/k$", "e", "dimensionless pressure (log scale)")
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_minor_locator(LogLocator(base=10, subs=(3.0, 4.0, 6.0, 7.0, 8.0, 9.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
    # nu_c per mixture with the paper's linear fit (Eq. nuceqn)
    seen = {}
    for r in rows:
        seen[(r["beta"], r.get("seed", 0))] = r["nu_c"]
    ax = axes[1, 2]
    ax.plot([b for (b, _s) in seen], list(seen.values()), "ks", ms=4, label="granmix (each run)")
    xs = [BETA_MIN + (1 - BETA_MIN) * i / 50 for i in range(51)]
    ax.plot(xs, [0.646 + (0.682 - 0.646) * (x - BETA_MIN) / (1 - BETA_MIN) for x in xs], "r--",
            label="paper's linear fit, $\\nu_c$ from 0.646 to 0.682")
    ax.set_xlabel("fraction of fines $\\beta = N_B^T/(N_A^T+N_B^T)$")
    ax.set_ylabel("$\\nu_c$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    letter_panel(ax, "f", "jamming volume fraction of each mixture")
    handles, labels = axes[0, 1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=10, frameon=False,
               title="volume fraction $\\nu$ of the states (lines in panels a-e)", title_fontsize=10)
    fig.suptitle(f"granmix sweep: {d}")
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    path = os.path.join(out, "sweep.png")
    fig.savefig(path, dpi=110)
    print(path)


if __name__ == "__main__":
    main()
