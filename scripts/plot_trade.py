#!/usr/bin/python3
"""The speed/accuracy trade as a figure per system (docs/accuracy.md): for each shortcut, its
speed-up against the reference (x) and its shift in units of its standard error (y, |shift| /
stderr) per quantity, with the 2-stderr line; a second panel the shift itself in % with its
error bar. What a user reads to pick settings: far right and below the line is free speed.

    /usr/bin/python3 scripts/plot_trade.py [--csv docs/data/accuracy/trade.csv] [--out docs/figures]
"""
import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

QUANTITIES = [("K", "bulk modulus K"), ("p", "pressure p"), ("C_star", "coordination C*"), ("nu_c", "jamming nu_c")]
MARKERS = {"K": "o", "p": "s", "C_star": "^", "nu_c": "D"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--csv", default="docs/data/accuracy/trade.csv")
    ap.add_argument("--out", default="docs/figures")
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.csv)))
    for system in sorted({r["system"] for r in rows}):
        sel = [r for r in rows if r["system"] == system and r["quantity"] in dict(QUANTITIES)]
        settings = []
        for r in sel:
            key = (r["setting"], r["value"])
            if key not in settings:
                settings.append(key)
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5.2))
        for q, label in QUANTITIES:
            xs, ys, ss, es = [], [], [], []
            for r in sel:
                if r["quantity"] != q:
                    continue
                sh, se, sp = float(r["shift"]), float(r["stderr"]), float(r["speedup"])
                if se != se:
                    continue
                xs.append(sp)
                ys.append(abs(sh) / se if se > 0 else 0.0)
                ss.append(100 * sh)
                es.append(100 * se)
            ax1.scatter(xs, ys, marker=MARKERS[q], label=label, alpha=0.8)
            ax2.errorbar(xs, ss, yerr=es, fmt=MARKERS[q], label=label, alpha=0.8, capsize=2)
        for r in sel:
            if r["quantity"] == "K":
                ax2.annotate("%s %s" % (r["setting"], r["value"]), (float(r["speedup"]), 100 * float(r["shift"])),
                             fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax1.axhline(2, color="k", lw=0.8, ls="--")
        ax1.text(ax1.get_xlim()[1], 2, " 2 stderr", va="bottom", ha="right", fontsize=8)
        ax1.set_xscale("log")
        ax1.set_xlabel("speed-up against the paper's settings (CPU time, median over seeds)")
        ax1.set_ylabel("|shift| / standard error")
        ax1.set_title("(a) %s: is the shift resolved?" % system)
        ax1.legend(fontsize=8)
        ax2.set_xscale("log")
        ax2.axhline(0, color="k", lw=0.8)
        ax2.set_xlabel("speed-up against the paper's settings")
        ax2.set_ylabel("shift, mean paired (x - x_ref) / |x_ref| (%)")
        ax2.set_title("(b) %s: the shift with its error" % system)
        fig.tight_layout()
        os.makedirs(a.out, exist_ok=True)
        path = os.path.join(a.out, "accuracy_trade_%s.png" % system)
        fig.savefig(path, dpi=110)
        print("written", path)


if __name__ == "__main__":
    main()
