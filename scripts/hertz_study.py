#!/usr/bin/env python3
"""The Hertz law on the paper's monodisperse reference, against the linear law (issue 12).

Runs the paper's protocol (N_A = 1000, N_B = 50 of the same radius: the monodisperse
reference) with material.law = linear and hertz for several seeds, unloading from
nu_max = 0.70 (Hertz theory is a small-strain theory: at nu = 0.70 the largest overlaps are a
few percent of a radius), then measures per run
  - nu_c, the protocol's jamming density (granmix's own: p_n^(1/a) below 1e-5 on unloading,
    a = the law's pressure exponent), and the free fit below;
  - the exponent a of p_n = A (nu - nu_c)^a through the relaxed (static) states at
    nu = 0.646 ... 0.70, with nu_c free (grid over nu_c, least squares in log-log), and the
    same on the dynamic unloading branch (pv.csv) over 1e-4 < y < 1e-2 with y = p_n^(1/a_law);
  - K and p at the captured states, and the slope d ln K / d ln p through them.
The jamming density does not depend on the force law; the exponents should be near 1 (linear)
and 3/2 (Hertz), and K ~ p^0 (linear) against p^(1/3) (Hertz) as nu -> nu_c (O'Hern, Silbert,
Liu & Nagel, PRE 68, 011306 (2003): p ~ (nu - nu_c)^(alpha - 1), K ~ (nu - nu_c)^(alpha - 2)
for a pair potential ~ delta^alpha).

Writes docs/data/hertz/runs.csv (one row per run) and prints the summary table with the
commands that made it. Resumable: finished runs are kept (granmix run resumes the others).

  /usr/bin/python3 scripts/hertz_study.py --exe build/release/granmix --out runs/hertz --seeds 4 --jobs 2
"""
import argparse
import csv
import math
import os
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

LAWS = ("linear", "hertz")
EXPONENT = {"linear": 1.0, "hertz": 1.5}
NU_STATES = [0.646, 0.65, 0.655, 0.66, 0.67, 0.68, 0.69, 0.70]


def config(law, seed):
    return f"""[mixture]
n_a = 1000
n_b = 50
seed = {seed}

[material]
law = "{law}"

[protocol]
nu_max = 0.70
nu_states = {NU_STATES}
"""


def run_one(exe, out, law, seed):
    d = os.path.join(out, f"{law}_s{seed}")
    if os.path.exists(os.path.join(d, "run.json")):
        return d, 0.0
    os.makedirs(out, exist_ok=True)
    cfg = os.path.join(out, f"{law}_s{seed}.toml")
    with open(cfg, "w") as f:
        f.write(config(law, seed))
    t0 = time.time()
    r = subprocess.run([exe, "run", cfg, "--out", d, "--quiet"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"granmix run {cfg} failed:\n{r.stderr}")
    return d, time.time() - t0


def linfit(x, y):
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    b = sum((a - mx) * (c - my) for a, c in zip(x, y)) / sxx
    a = my - b * mx
    res = sum((c - a - b * xx) ** 2 for xx, c in zip(x, y))
    return a, b, res


def exponent_fit(pv_rows, a_law, nu_c_protocol):
    """Fit p_n = A (nu - nu_c)^a on the unloading samples with 1e-4 < y < 1e-2."""
    pts = [(r["nu"], r["p_n"]) for r in pv_rows if r["stage"] == "unload" and r["p_n"] > 0]
    pts = [(nu, p) for nu, p in pts if 1e-4 < p ** (1 / a_law) < 1e-2]
    if len(pts) < 6:
        return math.nan, math.nan, math.nan
    nu_lo = min(nu for nu, _ in pts)
    # fixed nu_c: the protocol's
    x = [math.log(nu - nu_c_protocol) for nu, _ in pts if nu > nu_c_protocol]
    y = [math.log(p) for nu, p in pts if nu > nu_c_protocol]
    a_fixed = linfit(x, y)[1] if len(x) >= 6 else math.nan
    # free nu_c: grid search below the lowest fitted sample
    best = (math.inf, math.nan, math.nan)
    for k in range(1, 4001):
        nc = nu_lo - 1e-6 * k
        xs = [math.log(nu - nc) for nu, _ in pts]
        ys = [math.log(p) for _, p in pts]
        _, b, res = linfit(xs, ys)
        if res < best[0]:
            best = (res, nc, b)
    return a_fixed, best[2], best[1]


def states_fit(rows):
    """p_n = A (nu - nu_c)^a through the relaxed states, nu_c free (grid below the lowest)."""
    pts = [(r["nu"], r["p_n"]) for r in rows]
    if len(pts) < 4:
        return math.nan, math.nan
    nu_lo = min(nu for nu, _ in pts)
    best = (math.inf, math.nan, math.nan)
    for k in range(1, 20001):
        nc = nu_lo - 1e-6 * k
        _, b, res = linfit([math.log(nu - nc) for nu, _ in pts], [math.log(p) for _, p in pts])
        if res < best[0]:
            best = (res, nc, b)
    return best[2], best[1]


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k, v in r.items():
            try:
                r[k] = float(v)
            except (TypeError, ValueError):
                pass
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--exe", default="build/release/granmix")
    ap.add_argument("--out", default="runs/hertz")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--table", default="docs/data/hertz/runs.csv")
    a = ap.parse_args()
    todo = [(law, s) for s in range(1, a.seeds + 1) for law in LAWS]
    t0 = time.time()
    with ThreadPoolExecutor(a.jobs) as ex:
        futs = [ex.submit(run_one, a.exe, a.out, law, s) for law, s in todo]
        for k, fu in enumerate(futs, 1):
            d, sec = fu.result()
            el = time.time() - t0
            print(f"[{k}/{len(todo)}] {d} ({sec:.0f} s; {el:.0f} s elapsed, ETA {el / k * (len(todo) - k):.0f} s)",
                  file=sys.stderr, flush=True)
    out_rows = []
    for law, s in todo:
        d = os.path.join(a.out, f"{law}_s{s}")
        st = read_csv(os.path.join(d, "states.csv"))
        pv = read_csv(os.path.join(d, "pv.csv"))
        nu_c = st[0]["nu_c"]
        a_pv, a_pv_free, nu_c_pv = exponent_fit(pv, EXPONENT[law], nu_c)
        # the relaxed (static) states: p_n = A (nu - nu_c)^a with nu_c free
        jam = [r for r in st if isinstance(r["p_n"], float) and r["p_n"] > 0]
        a_st, nu_c_st = states_fit(jam)
        jam.sort(key=lambda r: r["p_n"])
        slope = linfit([math.log(r["p_n"]) for r in jam], [math.log(r["K"]) for r in jam])[1]
        row = {"law": law, "seed": s, "nu_c": nu_c, "nu_c_fit": st[0]["nu_c_fit"], "nu_c_states": nu_c_st,
               "exponent_states": a_st, "nu_c_pv": nu_c_pv, "exponent_pv": a_pv_free, "dlnK_dlnp": slope}
        for r in sorted(st, key=lambda r: r["nu"]):
            row[f"p_n_{r['nu']:.3f}"] = r["p_n"]
            row[f"K_{r['nu']:.3f}"] = r["K"]
        out_rows.append(row)
    os.makedirs(os.path.dirname(a.table), exist_ok=True)
    with open(a.table, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out_rows[0]))
        w.writeheader()
        for r in out_rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    print(f"wrote {a.table}")

    def ms(vals):
        vals = [v for v in vals if not math.isnan(v)]
        if len(vals) < 2:
            return f"{vals[0]:.4f}" if vals else "nan"
        return f"{statistics.mean(vals):.4f} +- {statistics.stdev(vals) / math.sqrt(len(vals)):.4f}"

    print(f"\n{a.seeds} seeds per law; mean +- standard error")
    print("| law | nu_c (protocol: threshold) | nu_c_fit (protocol: line) | nu_c (states fit) | exponent a (states) "
          "| nu_c (unloading p-V fit) | a (unloading p-V) | d ln K / d ln p (states) |")
    print("|---|---|---|---|---|---|---|---|")
    for law in LAWS:
        rs = [r for r in out_rows if r["law"] == law]
        cols = ["nu_c", "nu_c_fit", "nu_c_states", "exponent_states", "nu_c_pv", "exponent_pv", "dlnK_dlnp"]
        print(f"| {law} | " + " | ".join(ms([r[c] for r in rs]) for c in cols) + " |")
    for c in ("nu_c", "nu_c_fit", "nu_c_states", "nu_c_pv"):
        dn = [r2[c] - r1[c] for r1 in out_rows if r1["law"] == "linear"
              for r2 in out_rows if r2["law"] == "hertz" and r2["seed"] == r1["seed"]]
        print(f"{c}(hertz) - {c}(linear), paired by seed: {ms(dn)}")
    sd = statistics.stdev([r["nu_c"] for r in out_rows if r["law"] == "linear"]) if a.seeds > 1 else math.nan
    print(f"seed scatter of nu_c (linear, sd): {sd:.4f}")


if __name__ == "__main__":
    main()
