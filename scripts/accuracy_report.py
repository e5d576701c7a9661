#!/usr/bin/python3
"""Table of bench/validation/accuracy.sh: every shortcut against its reference setting.

Reads runs/accuracy/<sys>_<setting>_<value>/ (states.csv, run.json) and <sys>_default/ (the
defaults of docs/user-guide.md: dt 1/50, tol 1e-6, mass 1, rate 1e-4, skin 0.4), writes one row
per (system, setting, value, nu) with the relative differences to the reference of the setting
(dt 1/100, tol 1e-8, mass 1, rate 5e-5, skin 0.4) and the speed-up in wall time, and prints a
markdown table. Missing runs are skipped (and listed).
  /usr/bin/python3 scripts/accuracy_report.py --runs runs/accuracy --csv docs/data/accuracy/accuracy.csv
"""
import argparse
import csv
import json
import math
import os

QUANT = ["K", "K_linear", "C_star", "p", "nu_c"]
# setting -> (config key, values as run-name suffixes, default suffix, reference suffix)
SETTINGS = {
    "dt_fraction": ("dt", ["10", "20", "50", "100"], "50", "100"),
    "relax_force_tol": ("tol", ["1e-4", "1e-6", "1e-8"], "1e-6", "1e-8"),
    "mass_scaling": ("mass", ["1", "10", "100"], "1", "1"),
    "strain_rate_tc": ("rate", ["2e-4", "1e-4", "5e-5"], "1e-4", "5e-5"),
    "skin": ("skin", ["0.1", "0.4", "1.0"], "0.4", "0.4"),
    "seed": ("seed", ["1", "2", "3"], "1", "1"),
}
SYSTEMS = {"mix": 320, "mono": 8}


def value_of(setting, suffix):
    return 1.0 / float(suffix) if setting == "dt_fraction" else float(suffix)


def load(path):
    if not os.path.isfile(os.path.join(path, "states.csv")):
        return None
    with open(os.path.join(path, "states.csv")) as f:
        rows = {round(float(r["nu"]), 4): r for r in csv.DictReader(f)}
    with open(os.path.join(path, "run.json")) as f:
        wall = float(json.load(f)["wall_s"])
    return rows, wall


def rel(x, ref):
    try:
        x, ref = float(x), float(ref)
    except (TypeError, ValueError):
        return float("nan")
    return (x - ref) / abs(ref) if ref != 0 else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", default="runs/accuracy")
    ap.add_argument("--csv", default="docs/data/accuracy/accuracy.csv")
    a = ap.parse_args()
    out, missing = [], []
    for sysname in SYSTEMS:
        for setting, (key, values, default, ref) in SETTINGS.items():
            if setting in ("mass_scaling", "seed") and sysname == "mono":
                continue
            def run_dir(v):
                return os.path.join(a.runs, f"{sysname}_default" if v == default else f"{sysname}_{key}_{v}")
            refrun = load(run_dir(ref))
            for v in values:
                r = load(run_dir(v))
                if r is None:
                    missing.append(f"{sysname} {setting}={v}")
                    continue
                rows, wall = r
                for nu, row in sorted(rows.items()):
                    rec = {"system": sysname, "n_b": SYSTEMS[sysname], "setting": setting,
                           "value": f"{value_of(setting, v):.6g}", "reference": f"{value_of(setting, ref):.6g}",
                           "run": os.path.basename(run_dir(v)), "nu": nu}
                    for q in QUANT:
                        rec[q] = row.get(q, "")
                    rec["wall_s"] = f"{wall:.2f}"
                    for q in QUANT:
                        rec["rel_" + q] = (f"{rel(row.get(q), refrun[0][nu].get(q)):.3e}"
                                           if refrun and nu in refrun[0] else "")
                    rec["speedup"] = f"{refrun[1] / wall:.3g}" if refrun else ""
                    out.append(rec)
    os.makedirs(os.path.dirname(a.csv) or ".", exist_ok=True)
    cols = ["system", "n_b", "setting", "value", "reference", "run", "nu"] + QUANT + ["wall_s"] + \
           ["rel_" + q for q in QUANT] + ["speedup"]
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(out)
    print("| system | setting | value | nu | K | rel K | rel K_linear | rel C* | rel p | rel nu_c | wall (s) | speed-up |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    def fmt(s):
        try:
            x = float(s)
        except ValueError:
            return "-"
        return "0" if x == 0 else (f"{x:.1e}" if not math.isnan(x) else "-")
    for r in out:
        print(f"| {r['system']} | {r['setting']} | {r['value']} | {r['nu']} | {float(r['K']):.4g} | "
              f"{fmt(r['rel_K'])} | {fmt(r['rel_K_linear'])} | {fmt(r['rel_C_star'])} | {fmt(r['rel_p'])} | "
              f"{fmt(r['rel_nu_c'])} | {r['wall_s']} | {r['speedup'] or '-'} |")
    if missing:
        print("\nnot run: " + ", ".join(missing))
    stability(a)


def stability(a):
    """dt_fraction beyond the study's range (runs <sys>_dt_*, <sys>_dtmax_*): completed or the
    InstabilityError message of the log; written next to the CSV as stability.csv."""
    rows = []
    for name in sorted(os.listdir(a.runs)) if os.path.isdir(a.runs) else []:
        if not name.endswith(".toml") or ("_dt_" not in name and "_dtmax_" not in name):
            continue
        base = name[:-5]
        sysname, kind, v = base.split("_", 2)
        frac = 1.0 / float(v) if kind == "dt" else float(v)
        r = load(os.path.join(a.runs, base))
        log = os.path.join(a.runs, base + ".log")
        msg = ""
        if r is None and os.path.isfile(log):
            msg = " ".join(l.strip() for l in open(log) if "unstable" in l or "rror" in l)[:400]
        rows.append({"system": sysname, "dt_fraction": f"{frac:.4g}",
                     "completed": int(r is not None), "wall_s": f"{r[1]:.2f}" if r else "",
                     "message": msg if r is None else ""})
    rows.sort(key=lambda x: (x["system"], float(x["dt_fraction"])))
    path = os.path.join(os.path.dirname(a.csv) or ".", "stability.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["system", "dt_fraction", "completed", "wall_s", "message"])
        w.writeheader()
        w.writerows(rows)
    print("\n| system | dt / min t_c | completed | wall (s) | message |\n|---|---|---|---|---|")
    for x in rows:
        print(f"| {x['system']} | {x['dt_fraction']} | {'yes' if x['completed'] else 'no'} | "
              f"{x['wall_s'] or '-'} | {x['message'] or '-'} |")


if __name__ == "__main__":
    main()
