#!/usr/bin/python3
"""Builds the tables of docs/validation.md from committed sweep results.

usage: /usr/bin/python3 scripts/validation_report.py STATES.csv|SWEEP_DIR [...] > report.md

Each table puts the paper's value (or claim) beside ours and the difference. The paper gives
most results as figures; where it states a number in the text (nu_c^0 = 0.646, nu_c^1 = 0.682,
~2% rattlers near jamming, p_0 ~ 0.043, D ~ 0.425, K enhanced up to ~20%) that is the
reference; elsewhere the claim is qualitative and the table says whether it holds.
"""
import csv
import math
import sys
from collections import defaultdict


def expand(paths):
    """A sweep directory stands for the states.csv of each of its finished runs."""
    import glob
    import os
    out = []
    for p in paths:
        if os.path.isdir(p):
            out += sorted(glob.glob(os.path.join(p, "runs", "*", "states.csv")))
        else:
            out.append(p)
    return out


def rows_of(paths):
    out = []
    for p in expand(paths):
        with open(p) as f:
            for r in csv.DictReader(f):
                d = {}
                for k, v in r.items():
                    try:
                        d[k] = float(v) if v != "" else math.nan
                    except ValueError:
                        d[k] = v
                out.append(d)
    return out


def fmt(x, n=4):
    return "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{n}g}"


def mean(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return sum(xs) / len(xs) if xs else math.nan


def main():
    rows = rows_of(sys.argv[1:])
    if not rows:
        sys.exit("no rows")
    nus = sorted({round(r["nu"], 3) for r in rows})
    nbs = sorted({int(r["N_B_total"]) for r in rows})
    grid = defaultdict(list)  # (n_b, nu) -> rows over seeds
    for r in rows:
        grid[(int(r["N_B_total"]), round(r["nu"], 3))].append(r)
    print(f"Rows: {len(rows)}; N_B = {nbs}; nu = {nus}; seeds per point up to "
          f"{max(len(v) for v in grid.values())}.\n")

    # ---- monodisperse reference
    mono = [n for n in nbs if abs(grid[(n, nus[0])][0]["size_ratio"] - 1) < 1e-9]
    if mono:
        m = mono[0]
        print("## Monodisperse reference (N_B = %d, r_B = r_A)\n" % m)
        print("| quantity | paper | granmix | difference |\n|---|---|---|---|")
        nuc = mean([r["nu_c"] for nu in nus for r in grid[(m, nu)]])
        print(f"| nu_c^0 | 0.646 | {fmt(nuc)} | {fmt(nuc - 0.646, 2)} |")
        lo = grid[(m, nus[0])]
        ratt = mean([1 - r["N4"] / r["N"] for r in lo])
        print(f"| rattler fraction at nu = {nus[0]} | ~0.02 near jamming | {fmt(ratt, 3)} | |")
        print(f"| nu*/nu at nu = {nus[0]} | ~0.98 | {fmt(mean([r['nu_star'] / r['nu'] for r in lo]))} | |")
        cs = [mean([r["C_star"] for r in grid[(m, nu)]]) for nu in nus]
        print(f"| C* over nu = {nus[0]}..{nus[-1]} | >= 6, growing | {' '.join(fmt(c, 4) for c in cs)} | "
              f"{'grows' if all(b > a for a, b in zip(cs, cs[1:])) else 'NOT monotonic'} |")
        p0 = mean([r.get("p0_measured", math.nan) for nu in nus for r in grid[(m, nu)]])
        print(f"| p_0 (appendix C) | ~0.043 | {fmt(p0)} | {fmt(p0 - 0.043, 2)} |")
        D = mean([r.get("D_fit", math.nan) for nu in nus for r in grid[(m, nu)]])
        print(f"| D of <Delta_c> = D ln(nu/nu_c) | ~0.425 | {fmt(D)} | {fmt(D - 0.425, 2)} |\n")

    # ---- K(beta) per nu (Fig. bulkvskappa)
    print("## Bulk modulus K(beta) (Fig. bulkvskappa)\n")
    # column K is the method of protocol.bulk_modulus, named in K_method; tables from before
    # that column were all made with the paper's perturbation
    methods = sorted({r.get("K_method") if isinstance(r.get("K_method"), str) else "perturbation" for r in rows})
    print(f"K by: {', '.join(methods)} (column K_method; empty = perturbation, the tables before it).\n")
    print("| nu | " + " | ".join(f"N_B={n}" for n in nbs) + " | K(beta=1) | max K / K(mono) | paper |")
    print("|---" * (len(nbs) + 4) + "|")
    for nu in nus:
        ks = [mean([r["K"] for r in grid[(n, nu)]]) for n in nbs]
        kb1 = mean([r.get("K_beta1", math.nan) for n in nbs for r in grid[(n, nu)]])
        gain = max(k for k in ks if not math.isnan(k)) / ks[0] if ks and not math.isnan(ks[0]) else math.nan
        claim = "monotonic decrease" if nu < 0.74 else "maximum, up to ~+20% at the densest"
        print(f"| {nu} | " + " | ".join(fmt(k) for k in ks) + f" | {fmt(kb1)} | {fmt(gain)} | {claim} |")
    print()

    # ---- per-mixture table of the structure
    for key, title in [("C_star", "C* (Fig. cstar)"), ("nu_star", "nu* (Fig. nu)"), ("Fv", "F_v (Fig. FvT)"),
                       ("p", "p (Fig. nonpres)"), ("NB_NA", "N_B/N_A non-rattlers (Fig. NB)")]:
        print(f"## {title}\n")
        print("| nu | " + " | ".join(f"N_B={n}" for n in nbs) + " |")
        print("|---" * (len(nbs) + 1) + "|")
        for nu in nus:
            vals = []
            for n in nbs:
                g = grid[(n, nu)]
                if key == "NB_NA":
                    vals.append(mean([r["N_B"] / r["N_A"] for r in g]))
                else:
                    vals.append(mean([r[key] for r in g]))
            print(f"| {nu} | " + " | ".join(fmt(v) for v in vals) + " |")
        print()

    # ---- nu_c(beta) and the linear fit (Eq. nuceqn)
    print("## Jamming point nu_c(beta) (Fig. nuc, Eq. nuceqn)\n")
    bmin = 0.05 / 1.05
    pts = []
    print("| N_B_total | beta | r_B/r_A | nu_c (granmix) | paper fit (nu_c^1 = 0.682) |\n|---|---|---|---|---|")
    for n in nbs:
        g = [r for nu in nus for r in grid[(n, nu)]]
        b, nc = g[0]["beta"], mean([r["nu_c"] for r in g])
        pts.append((b, nc))
        print(f"| {n} | {fmt(b)} | {fmt(g[0]['size_ratio'])} | {fmt(nc)} | {fmt(0.646 + 0.036 * (b - bmin) / (1 - bmin))} |")
    fit = [(b, nc) for b, nc in pts if b <= 0.8 and not math.isnan(nc)]
    if len(fit) >= 2:
        nc0 = pts[0][1]
        num = sum((nc - nc0) * (b - bmin) / (1 - bmin) for b, nc in fit)
        den = sum(((b - bmin) / (1 - bmin)) ** 2 for b, nc in fit)
        nc1 = nc0 + num / den if den > 0 else math.nan
        print(f"\nLinear fit up to beta = 0.8 with nu_c^0 = {fmt(nc0)} (ours): nu_c^1 = {fmt(nc1)} (paper 0.682).\n")

    # ---- predictions against measurements
    print("## Predictions against measurements (Eqs. isofabriceq1, pstarmain, Bpredict)\n")
    print("| nu | N_B_total | Fv | g3 nu* C* (chi fit) | p | p pred (measured p_0) | K | K pred | K pred as printed |")
    print("|---|---|---|---|---|---|---|---|---|")
    for nu in nus:
        for n in nbs:
            g = grid[(n, nu)]
            print(f"| {nu} | {n} | {fmt(mean([r['Fv'] for r in g]))} | {fmt(mean([r.get('Fv_pred_chi', math.nan) for r in g]))} | "
                  f"{fmt(mean([r['p'] for r in g]))} | {fmt(mean([r.get('p_pred', math.nan) for r in g]))} | "
                  f"{fmt(mean([r['K'] for r in g]))} | {fmt(mean([r.get('K_pred', math.nan) for r in g]))} | "
                  f"{fmt(mean([r.get('K_pred_literal', math.nan) for r in g]))} |")


if __name__ == "__main__":
    main()
