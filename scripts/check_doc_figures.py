#!/usr/bin/env python3
"""Recomputes figures quoted in README.md and docs/*.md from the committed data
(docs/data/paper/*.csv, docs/data/perf/quick_sweep.log) and checks each against the text.

usage: /usr/bin/python3 scripts/check_doc_figures.py [REPO]   (exit 1 if a figure disagrees)

Each check: the value recomputed here, the value as quoted (rounded as in the text), the file
that quotes it, and the quoted phrase that must still be in that file (so an edit of the text
without an edit here is noticed too)."""
import csv, math, os, re, statistics as st, sys
from collections import defaultdict

root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
rows = list(csv.DictReader(open(os.path.join(root, "docs/data/paper/states.csv"))))
timings = list(csv.DictReader(open(os.path.join(root, "docs/data/paper/timings_rerun.csv"))))

def num(r, k):
    v = r.get(k, "")
    return float(v) if v not in ("", None) else math.nan

by = defaultdict(list)  # (N_B, nu) -> rows (seeds)
for r in rows:
    by[(int(r["N_B_total"]), float(r["nu"]))].append(r)
def mean_of(nb, nu, k):
    return st.mean(num(r, k) for r in by[(nb, nu)])

failures = 0
def check(what, value, quoted, tol, path, phrase):
    global failures
    text = open(os.path.join(root, path)).read()
    ok = abs(value - quoted) <= tol and phrase in text
    why = "" if phrase in text else f"  (phrase not found in {path}: {phrase!r})"
    print(f"{'ok  ' if ok else 'FAIL'} {what}: data {value:.6g}, quoted {quoted:g} ({path}){why}")
    failures += 0 if ok else 1

# K_pred (consistent Eq. Bpredict) against K
rel = lambda r: (num(r, "K_pred") - num(r, "K")) / num(r, "K")
small = [k for k in by if k[0] <= 800]
seed_means = {k: st.mean(rel(r) for r in by[k]) for k in small}
singles = [rel(r) for k in small for r in by[k]]
worst = min(seed_means, key=seed_means.get)
check("K_pred/K - 1, N_B <= 800, lowest seed mean (%)", 100 * seed_means[worst], -5.8, 0.05, "docs/validation.md", "-5.8% (N_B = 200, nu = 0.69)")
check("  ... at N_B", worst[0], 200, 0, "docs/validation.md", "N_B = 200, nu = 0.69")
check("K_pred/K - 1, N_B <= 800, highest seed mean (%)", 100 * max(seed_means.values()), 1.2, 0.05, "docs/validation.md", "and +1.2%")
check("K_pred/K - 1, N_B <= 800, lowest single row (%)", 100 * min(singles), -6.7, 0.05, "docs/validation.md", "-6.7% and +6.4%")
check("K_pred/K - 1, N_B <= 800, highest single row (%)", 100 * max(singles), 6.4, 0.05, "docs/validation.md", "-6.7% and +6.4%")
check("K_pred/K - 1, same (notebooks.md) (%)", 100 * seed_means[worst], -5.8, 0.05, "docs/notebooks.md", "seed means -5.8% at N_B = 200, nu = 0.69, to +1.2%")
check("K_pred, N_B = 50, nu = 0.69 (seed mean)", mean_of(50, 0.69, "K_pred"), 0.4226, 5e-5, "docs/validation.md", "0.4226 vs 0.4200 at")
check("K, N_B = 50, nu = 0.69 (seed mean)", mean_of(50, 0.69, "K"), 0.4200, 5e-5, "docs/validation.md", "0.4226 vs 0.4200 at")
check("K_pred, N_B = 50, nu = 0.82 (seed mean)", mean_of(50, 0.82, "K_pred"), 0.7363, 5e-5, "docs/validation.md", "0.7363 vs 0.7426 at 0.82")
check("K, N_B = 50, nu = 0.82 (seed mean)", mean_of(50, 0.82, "K"), 0.7426, 5e-5, "docs/validation.md", "0.7363 vs 0.7426 at 0.82")
check("K_pred/K - 1 at N_B = 2500, nu = 0.82 (%)", 100 * st.mean(rel(r) for r in by[(2500, 0.82)]), 16, 0.5, "docs/validation.md", "over-predicts by 16% at")
allrel = [rel(r) for r in rows]
check("K_pred/K - 1, mean over all rows (%)", 100 * st.mean(allrel), 3.7, 0.05, "docs/notebooks.md", "mean +3.7%")
check("K_pred/K - 1, largest (%)", 100 * max(allrel), 54, 0.5, "docs/notebooks.md", "up to 54%")
check("K_pred_literal/K, mean", st.mean(num(r, "K_pred_literal") / num(r, "K") for r in rows), 2.07, 0.005, "docs/notebooks.md", "2.07 x K")
kbb = 100 * max(abs(num(r, "K_BB")) / num(r, "K") for r in rows)
print(f"     max |K_BB|/K = {kbb:.3f}%")
check("max |K_BB|/K below 0.8% (1 = yes)", 1.0 if kbb < 0.8 else 0.0, 1, 0, "docs/notebooks.md", "< 0.8% of K")
# K enhancement by the fines at r_B/r_A = 0.27 (N_B = 2500) against the monodisperse N_B = 50
for nu, q in ((0.82, 19.5), (0.80, 15.7)):
    check(f"K(N_B = 2500)/K(N_B = 50) - 1 at nu = {nu} (%)", 100 * (mean_of(2500, nu, "K") / mean_of(50, nu, "K") - 1), q, 0.05,
          "docs/notebooks.md", f"+19.5% at nu = 0.82, +15.7% at 0.80")

# docs/notebooks.md, "The paper's numbers beside ours"
nb = "docs/notebooks.md"
check("nu_c of N_B = 50 (seed mean)", st.mean(num(r, "nu_c") for r in rows if r["N_B_total"] == "50"), 0.6454, 5e-5, nb, "| 0.646 | 0.6454 |")
check("max |Fv_pred_chi/Fv - 1| (%)", 100 * max(abs(num(r, "Fv_pred_chi") / num(r, "Fv") - 1) for r in rows), 4.8, 0.05, nb, "| up to 5% | 4.8% |")
check("max |Fv_pred_1/Fv - 1| (%)", 100 * max(abs(num(r, "Fv_pred_1") / num(r, "Fv") - 1) for r in rows), 18.5, 0.05, nb, "| 18.5% |")
check("smallest p_0 measured", min(num(r, "p0_measured") for r in rows), 0.0276, 5e-5, nb, "range 0.0276 ... 0.0481")
check("largest p_0 measured", max(num(r, "p0_measured") for r in rows), 0.0481, 5e-5, nb, "range 0.0276 ... 0.0481")
x = [math.log(num(r, "nu") / num(r, "nu_c")) for r in rows]
md = [num(r, "mean_Delta") for r in rows]
check("D fitted over all states", sum(a * b for a, b in zip(x, md) if a > 0) / sum(a * a for a in x if a > 0), 0.4335, 5e-5, nb, "| 0.425 | 0.4335 |")
check("min g_s at nu = 0.82", min(num(r, "g_s") for r in rows if r["nu"] == "0.82"), 0.81, 0.005, nb, "min 0.81 (nu = 0.82), 0.85 (0.78)")
check("min g_s at nu = 0.78", min(num(r, "g_s") for r in rows if r["nu"] == "0.78"), 0.85, 0.005, nb, "min 0.81 (nu = 0.82), 0.85 (0.78)")
pr = [(num(r, "p_pred") / num(r, "p") - 1, num(r, "nu")) for r in rows]
check("p_pred/p - 1, lowest at nu >= 0.72 (%)", 100 * min(a for a, n in pr if n >= 0.72), 3.1, 0.05, nb, "+3.1% ... +9.5% (nu >= 0.72)")
check("p_pred/p - 1, highest at nu >= 0.72 (%)", 100 * max(a for a, n in pr if n >= 0.72), 9.5, 0.05, nb, "+3.1% ... +9.5% (nu >= 0.72)")
check("p_pred/p - 1, highest at nu = 0.69 (%)", 100 * max(a for a, n in pr if n == 0.69), 16, 0.5, nb, "up to +16% at nu = 0.69")

# seed-to-seed scatter of K (|K_1 - K_2| / K_1)
pairs = {k: {r["seed"]: num(r, "K") for r in v} for k, v in by.items() if len(v) == 2}
sc = lambda cond: 100 * max(abs(v["1"] - v["2"]) / v["1"] for k, v in pairs.items() if cond(k[1]))
check("largest seed scatter of K at nu >= 0.72 (%)", sc(lambda nu: nu >= 0.72), 4.3, 0.05, "docs/validation.md", "seed scatter (up to 4.3%)")
check("largest seed scatter of K at nu = 0.69 (%)", sc(lambda nu: nu == 0.69), 11.5, 0.05, "docs/validation.md", "seed scatter there (11.5%)")
check("  ... at nu = 0.69 (README) (%)", sc(lambda nu: nu == 0.69), 11.5, 0.05, "README.md", "up to 11.5% at 0.69")
check("largest seed scatter of K at nu >= 0.72 (README) (%)", sc(lambda nu: nu >= 0.72), 4.3, 0.05, "README.md", "by up to 4.3% between seeds")

# cost of the whole sweep (timings_rerun.csv)
wall = [float(t["wall_s"]) for t in timings]
check("sum of the per-run wall times (s)", sum(wall), 3616, 0.5, "docs/validation.md", "3616 s of run time")
check("longest run (s)", max(wall), 1627, 0.5, "docs/validation.md", "longest run, N_B = 22500, took 1627 s")
check("longest run (min)", max(wall) / 60, 27, 0.5, "README.md", "takes 27 min")

# the quick sweep (docs/data/perf/quick_sweep.log)
log = open(os.path.join(root, "docs/data/perf/quick_sweep.log")).read()
cpu = float(re.search(r"User time \(seconds\): ([0-9.]+)", log).group(1)) + float(re.search(r"System time \(seconds\): ([0-9.]+)", log).group(1))
check("quick sweep CPU time (s)", cpu, 150.6, 0.05, "docs/data/perf/quick_sweep.log", "= 150.6 s")
check("quick sweep CPU time in the README (s)", cpu, 151, 0.5, "README.md", "costs 151 s of CPU time")

# the Hertz study (docs/data/hertz/runs.csv, rate.csv; scripts/hertz_study.py)
import importlib.util
_spec = importlib.util.spec_from_file_location("hertz_study", os.path.join(root, "scripts/hertz_study.py"))
hs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(hs)
hruns = list(csv.DictReader(open(os.path.join(root, "docs/data/hertz/runs.csv"))))
hm = lambda law, k: st.mean(num(r, k) for r in hruns if r["law"] == law)
def hpaired(k):
    lin = {r["seed"]: num(r, k) for r in hruns if r["law"] == "linear"}
    return st.mean(num(r, k) - lin[r["seed"]] for r in hruns if r["law"] == "hertz")
V = "docs/validation.md"
for law, vals in (("linear", (0.6423, 0.6433, 0.6429, 1.162, 0.160)), ("hertz", (0.6362, 0.6438, 0.6443, 1.604, 0.384))):
    phrase = f"| {law} | {vals[0]:.4f} +- "
    for k, q, tol in zip(("nu_c", "nu_c_fit", "nu_c_states", "exponent_states", "dlnK_dlnp"), vals, (5e-5, 5e-5, 5e-5, 5e-4, 5e-4)):
        check(f"Hertz study, {law}: mean {k}", hm(law, k), q, tol, V, phrase)
check("Hertz study: paired nu_c_fit difference", hpaired("nu_c_fit"), 0.0006, 5e-5, V, "0.0006 +- 0.0003 for nu_c_fit")
check("Hertz study: paired states-fit nu_c difference", hpaired("nu_c_states"), 0.0015, 5e-5, V, "0.0015 +- 0.0004 for the")
check("Hertz study: seed scatter of nu_c (linear, sd)", st.stdev(num(r, "nu_c") for r in hruns if r["law"] == "linear"), 0.0006, 5e-5, V, "seed scatter (standard deviation) of 0.0006")
check("Hertz study: paired threshold nu_c difference", hpaired("nu_c"), -0.0061, 5e-5, V, "0.0061 lower for Hertz")
check("Hertz study: exponent difference", hm("hertz", "exponent_states") - hm("linear", "exponent_states"), 0.44, 5e-3, V, "a_hertz - a_linear = 0.44")
check("Hertz study: K(p) slope difference", hm("hertz", "dlnK_dlnp") - hm("linear", "dlnK_dlnp"), 0.22, 5e-3, V, "a difference of 0.22")
def near_exponent(law):  # the states at nu <= 0.66 only
    out = []
    for r in (r for r in hruns if r["law"] == law):
        pts = [{"nu": float(k[4:]), "p_n": num(r, k)} for k in r if k.startswith("p_n_") and float(k[4:]) <= 0.66 + 1e-9]
        out.append(hs.states_fit([q for q in pts if q["p_n"] > 0])[0])
    return st.mean(out)
check("Hertz study: exponent, states at nu <= 0.66 (hertz)", near_exponent("hertz"), 1.580, 5e-4, V, "they are 1.580 and 1.115")
check("Hertz study: exponent, states at nu <= 0.66 (linear)", near_exponent("linear"), 1.115, 5e-4, V, "they are 1.580 and 1.115")
rate = list(csv.DictReader(open(os.path.join(root, "docs/data/hertz/rate.csv"))))
slow = [r for r in rate if float(r["strain_rate_tc"]) < 1e-4]
fast = [r for r in rate if float(r["strain_rate_tc"]) == 1e-4]
check("Hertz slow rate: threshold nu_c, seed 1", num(slow[0], "nu_c"), 0.6438, 5e-5, V, "nu_c is 0.6438 and 0.6439")
check("Hertz slow rate: threshold nu_c, seed 2", num(slow[1], "nu_c"), 0.6439, 5e-5, V, "nu_c is 0.6438 and 0.6439")
check("Hertz slow rate: nu_c_fit, seed 1", num(slow[0], "nu_c_fit"), 0.6442, 5e-5, V, "line fit (0.6442, 0.6443)")
check("Hertz slow rate: nu_c_fit, seed 2", num(slow[1], "nu_c_fit"), 0.6443, 5e-5, V, "line fit (0.6442, 0.6443)")
check("Hertz default rate: threshold nu_c, seed 1", num(fast[0], "nu_c"), 0.6360, 5e-5, V, "give 0.6360 and 0.6376")
check("Hertz default rate: threshold nu_c, seed 2", num(fast[1], "nu_c"), 0.6376, 5e-5, V, "give 0.6360 and 0.6376")

# the contact-law interface A/B and the Hertz cost (docs/data/perf/)
P = "docs/performance.md"
ab = {l.split()[0]: [float(x) for x in l.split()[1:4]] for l in open(os.path.join(root, "docs/data/perf/law_interface_ab.log"))
      if l.startswith(("step/", "compress/"))}
for key, label in (("step/NB=50/hgrid/skin=0.4", "step, W1 (N_B = 50)"), ("compress/NB=22500/hgrid/skin=0.4/from_nu=0.64", "compress, W2")):
    a_ns, b_ns, ratio = ab[key]
    check(f"law interface A/B {label}: ratio", ratio, float(f"{ratio:.3f}"), 0, P, f"| {label} | {a_ns:.2f} | {b_ns:.2f} | {ratio:.3f} |")
check("law interface A/B: largest ratio", max(v[2] for v in ab.values()), 1.005, 0, P, "No benchmark is slower by more than 3%: the largest ratio is 1.005")
hc = {r["benchmark"]: float(r["hertz_over_linear"]) for r in csv.DictReader(l for l in open(os.path.join(root, "docs/data/perf/hertz_cost.csv")) if not l.startswith("#"))}
check("Hertz cost, static W2", hc["step/NB=22500"], 3.97, 0.005, P, "2.9x, 3.0x and 4.0x")
check("Hertz cost, static W1", hc["step/NB=50"], 2.91, 0.005, P, "2.9x, 3.0x and 4.0x")
check("Hertz cost, compress W2", hc["compress/NB=22500"], 1.07, 0.005, P, "2.3x, 2.0x and 1.07x")

# the cost of output.trajectory_every (docs/user-guide.md) from docs/data/perf/trajectory_cost.log
runs = defaultdict(list)  # trajectory_every -> (wall, cpu, frames, bytes, xdmf bytes)
for line in open(os.path.join(root, "docs/data/perf/trajectory_cost.log")):
    if line.startswith("#") or not line.strip():
        continue
    f = line.split()
    runs[f[1]].append((float(f[2]), float(f[3]), int(f[5]), int(f[6]), int(f[7])))
def tmean(every, k):
    return st.mean(r[k] for r in runs[every])
ug = "docs/user-guide.md"
check("trajectory off: CPU s", tmean("0", 1), 4.76, 0.005, ug, "took 4.76 s of CPU (15.8 s wall)")
check("trajectory off: wall s", tmean("0", 0), 15.8, 0.05, ug, "took 4.76 s of CPU (15.8 s wall)")
check("trajectory every 10: CPU s", tmean("10", 1), 6.07, 0.005, ug, "6.07 s\n(22.0 s wall)")
check("trajectory every 10: wall s", tmean("10", 0), 22.0, 0.05, ug, "6.07 s\n(22.0 s wall)")
check("trajectory every 10: frames", tmean("10", 2), 691, 0, ug, "`trajectory_every = 10`, 691 frames")
check("trajectory every 100: CPU s", tmean("100", 1), 5.05, 0.005, ug, "5.05 s (16.8 s wall)")
check("trajectory every 100: wall s", tmean("100", 0), 16.8, 0.05, ug, "5.05 s (16.8 s wall)")
check("trajectory every 100: frames", tmean("100", 2), 70, 0, ug, "(70 frames)")
check("trajectory bytes per particle and frame", tmean("10", 3) / (691 * 525), 48.5, 0.05, ug, "48.5 bytes per particle")
check("trajectory every 10: MB", tmean("10", 3) / 1e6, 17.6, 0.05, ug, "17.6 MB for the 691")
check("trajectory every 100: MB", tmean("100", 3) / 1e6, 1.8, 0.05, ug, "1.8 MB for the 70")
check("trajectory XDMF KB per frame", tmean("10", 4) / 691 / 1e3, 2.4, 0.05, ug, "about 2.4 KB per frame")

# the paired accuracy study (docs/accuracy.md, docs/data/accuracy/trade.csv)
trade = {(r["system"], r["setting"], r["value"], r["quantity"]): r
         for r in csv.DictReader(open(os.path.join(root, "docs/data/accuracy/trade.csv")))}
acc = "docs/accuracy.md"
def tr(setting, value, q, col):
    return float(trade[("mono", setting, value, q)][col])
check("dt t_c/10: speed-up", tr("dt_fraction", "0.1", "K", "speedup"), 2.96, 0.005, acc, "| dt = t_c/10 | 2.96 |")
check("dt t_c/10: K shift (%)", 100 * tr("dt_fraction", "0.1", "K", "shift"), 0.64, 0.005, acc, "+0.64 +- 0.43")
check("dt t_c/10: K stderr (%)", 100 * tr("dt_fraction", "0.1", "K", "stderr"), 0.43, 0.005, acc, "+0.64 +- 0.43")
check("rate 4e-4: nu_c shift (%)", 100 * tr("strain_rate_tc", "0.0004", "nu_c", "shift"), -0.90, 0.005, acc, "**-0.90 +- 0.08**")
check("rate 4e-4: speed-up", tr("strain_rate_tc", "0.0004", "nu_c", "speedup"), 2.13, 0.005, acc, "| strain rate 4e-4 | 2.13 |")
check("tol 1e-4: K shift (%)", 100 * tr("relax_force_tol", "0.0001", "K", "shift"), 0.09, 0.005, acc, "**+0.09 +- 0.02**")
check("skin 1.0: p shift (%)", 100 * tr("skin", "1", "p", "shift"), -0.74, 0.005, acc, "-0.74 +- 0.40")
check("N_A 500: p shift (%)", 100 * tr("n_a", "500", "p", "shift"), 0.98, 0.005, acc, "**+0.98 +- 0.36**")
check("K linear vs perturbation (%)", 100 * tr("bulk_modulus", "linear", "K", "shift"), 0.16, 0.005, acc, "+0.16 +- 0.27")
check("seeds of the mono study", tr("dt_fraction", "0.1", "K", "n_seeds"), 6, 0, acc, "with 6 seeds")

print(f"{failures} disagreement(s)")
sys.exit(1 if failures else 0)
