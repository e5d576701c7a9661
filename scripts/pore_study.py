#!/usr/bin/python3
"""The link between the pores of the coarse skeleton and the fines (issue 5, docs/pores.md
"Pores and the optimal fine size").

usage: /usr/bin/python3 scripts/pore_study.py [--runs runs/paper/runs] [--cache runs/pores-study]
           [--granmix BIN] [--data docs/data/pores] [--figures docs/figures] [--no-figures]
           [--doc docs/pores.md]

1. Every finished relaxed state of a sweep (RUN/state_nu*.h5 with its state_nu*.json beside it)
   is analysed with `granmix pores --species A` (the A skeleton: species 0 only). The monodisperse
   runs (r_B = r_A) are analysed with `--species all` too: that is the base material. Results
   are cached per state in CACHE/states/RUN/state_nu*.A.json (and .all.json), keyed by the
   snapshot's size and mtime, so a rerun only analyses new states. Nothing is written next to
   the snapshots.
2. Per state: body and throat radius distributions (quantiles over r_A) and the fine-access
   fractions at the state's own r_B (definitions in docs/pores.md and in `access()` below).
3. Per nu: the measured r_B/r_A of the bulk-modulus maximum, the paper's prediction
   r_B = r_p (1 - ln(nu/nu_c)) with r_p = (r_8 + r_6)/2 = 0.478 r_A, and pore-based predictors.
4. Tables to DATA/*.csv, figures to FIGURES/pore_study_*.png, and the markdown tables to
   DATA/report.md; with --doc, also into the marked blocks of that file (docs/pores.md).
"""
import argparse
import bisect
import csv
import glob
import json
import math
import os
import subprocess
import sys
import tempfile
from collections import defaultdict

CACHE_VERSION = 1
HIST_BINS = 2000  # volume-weighted distribution resolution: r_max / 2000

R3 = 2 / math.sqrt(3) - 1   # triangular throat
R6 = math.sqrt(1.5) - 1     # tetrahedral hole
R4 = math.sqrt(2) - 1       # square throat, octahedral hole
R8 = math.sqrt(3) - 1       # cubic hole
R_P = (R8 + R6) / 2         # the paper's typical pore size, 0.478 r_A
LATTICE = {"$r_3$": R3, "$r_6$": R6, "$r_4$": R4, "$r_8$": R8}
QUANTILES = (0.1, 0.25, 0.5, 0.75, 0.9)
DIST_BIN, DIST_MAX = 0.025, 1.5  # bins (r / r_A) of the committed distributions


# ------------------------------------------------------------------------------------ analysis
def quantile(sorted_xs, q):
    """Linear interpolation between order statistics (numpy's default, as `granmix pores`)."""
    n = len(sorted_xs)
    if n == 0:
        return math.nan
    h = (n - 1) * q
    lo = math.floor(h)
    hi = min(lo + 1, n - 1)
    return sorted_xs[lo] + (h - lo) * (sorted_xs[hi] - sorted_xs[lo])


def run_pores(granmix, h5, species):
    """`granmix pores H5 --species S`: (JSON summary, sorted body radii, sorted throat radii), m."""
    with tempfile.TemporaryDirectory(prefix="pore_study_") as tmp:
        out = os.path.join(tmp, "pores.csv")
        cmd = [granmix, "pores", h5, "--species", species, "--bins", str(HIST_BINS), "--out", out]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)}: {res.stderr.strip()}")
        summary = json.loads(res.stdout.strip().splitlines()[-1])
        bodies, throats = [], []
        with open(out) as f:
            for row in csv.DictReader(f):
                (bodies if row["kind"] == "body" else throats).append(float(row["radius"]))
    return summary, sorted(bodies), sorted(throats)


def analyse(granmix, h5, species, state, cache_file):
    """Cached pore analysis of one snapshot: radii over r_A plus the state's measured values."""
    st = os.stat(h5)
    key = {"version": CACHE_VERSION, "size": st.st_size, "mtime_ns": st.st_mtime_ns,
           "species": species}
    if os.path.exists(cache_file):
        with open(cache_file) as f:
            c = json.load(f)
        if c.get("key") == key:
            return c
    print(f"granmix pores {h5} --species {species}", file=sys.stderr)
    summary, bodies, throats = run_pores(granmix, h5, species)
    ra = summary["r_A"]
    h = summary["body_histogram"]
    cum, acc = [0.0], 0.0
    for v in h["volume"]:
        acc += v
        cum.append(acc)
    keep = ("K", "K_linear", "K_linear_ok", "nu", "nu_nominal", "nu_c", "seed", "size_ratio",
            "r_A", "r_B", "N_A", "N_A_total", "N_B", "N_B_total", "beta", "C_star", "mean_Delta")
    c = {
        "key": key,
        "snapshot": h5,
        "state": {k: state.get(k) for k in keep},
        "summary": {k: v for k, v in summary.items() if k not in ("body_histogram", "hidden_indices")},
        "bodies": [round(r / ra, 7) for r in bodies],
        "throats": [round(r / ra, 7) for r in throats],
        # cumulative void-volume fraction of the bodies at the histogram edges (over r_A)
        "volume_edges": [e / ra for e in h["edges"]],
        "volume_cdf": cum,
    }
    os.makedirs(os.path.dirname(cache_file), exist_ok=True)
    tmp = cache_file + ".tmp"
    with open(tmp, "w") as f:
        json.dump(c, f)
    os.replace(tmp, cache_file)
    return c


def access(c, r):
    """Fine-access fractions of a skeleton for a fine of radius r (over r_A).

    touch:     fraction of pore bodies with r_body <= r: a single fine of radius r sitting in such
               a pore touches its cage all round (it cannot rattle; a larger fine is wedged in).
    touch_vol: the same weighted by void volume: the probability that a fine placed at a random
               point of the void (as the fines of the protocol's random gas are) sits in a pore it
               touches, i.e. the predicted fraction of fines in contact with the skeleton.
    host:      1 - touch = fine_access().bodies_hosting: bodies a fine fits in loosely.
    pass:      fraction of throats with r_throat >= r = fine_access().throats_passable (closed
               throats count in the denominator).
    """
    b, t = c["bodies"], c["throats"]
    touch = bisect.bisect_right(b, r) / len(b) if b else math.nan
    passable = (len(t) - bisect.bisect_left(t, r)) / len(t) if t else math.nan
    e, cdf = c["volume_edges"], c["volume_cdf"]
    if r >= e[-1]:
        tv = 1.0
    else:
        i = max(0, bisect.bisect_right(e, r) - 1)
        w = (r - e[i]) / (e[i + 1] - e[i]) if e[i + 1] > e[i] else 0
        tv = cdf[i] + w * (cdf[i + 1] - cdf[i])
    return {"touch": touch, "touch_vol": tv, "host": 1 - touch, "pass": passable}


def radius_quantile_inverse(sorted_xs, r):
    """Fraction of the list below r (empirical CDF)."""
    return bisect.bisect_left(sorted_xs, r) / len(sorted_xs) if sorted_xs else math.nan


def find_states(runs_dir, settle_s=60):
    """Finished states: state_nu*.h5 with its .json, neither touched in the last settle_s."""
    import time
    now = time.time()
    out = []
    for h5 in sorted(glob.glob(os.path.join(runs_dir, "*", "state_nu*.h5"))):
        js = h5[:-3] + ".json"
        if not os.path.exists(js):
            continue
        if now - max(os.path.getmtime(h5), os.path.getmtime(js)) < settle_s:
            continue
        out.append((h5, js))
    return out


# ------------------------------------------------------------------------------------ helpers
def mean(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return sum(xs) / len(xs) if xs else math.nan


def fmt(x, n=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    if isinstance(x, str):
        return x
    return f"{x:.{n}f}"


def write_csv(path, rows, cols):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(r.get(k), 5) if isinstance(r.get(k), float) else r.get(k, "") for k in cols])
    os.replace(tmp, path)


def pooled(caches):
    """Merges the radius lists of several snapshots (the seeds of one state)."""
    b = sorted(x for c in caches for x in c["bodies"])
    t = sorted(x for c in caches for x in c["throats"])
    return b, t


def peak(xs, ys):
    """Maximum of y(x) on a grid: (x of the largest sample, refined x, bracket, reached).

    x is ln(r_B/r_A). The refined position is the vertex of the parabola through the largest
    sample and its two neighbours (clamped to the bracket). At the end of the sampled range the
    maximum is not reached: the refined value is None and the bracket is open.
    """
    pts = sorted((x, y) for x, y in zip(xs, ys) if not math.isnan(y))
    if len(pts) < 2:
        return None
    i = max(range(len(pts)), key=lambda k: pts[k][1])
    x0 = pts[i][0]
    if i == 0 or i == len(pts) - 1:
        lo = pts[i - 1][0] if i > 0 else None
        hi = pts[i + 1][0] if i + 1 < len(pts) else None
        return {"x_grid": x0, "x_refined": None, "lo": lo, "hi": hi, "reached": False}
    (xa, ya), (xb, yb), (xc, yc) = pts[i - 1], pts[i], pts[i + 1]
    den = (xa - xb) * (xa - xc) * (xb - xc)
    A = (xc * (yb - ya) + xb * (ya - yc) + xa * (yc - yb)) / den
    B = (xc * xc * (ya - yb) + xb * xb * (yc - ya) + xa * xa * (yb - yc)) / den
    xv = -B / (2 * A) if A < 0 else xb
    xv = min(max(xv, xa), xc)
    return {"x_grid": x0, "x_refined": xv, "lo": xa, "hi": xc, "reached": True}


# ------------------------------------------------------------------------------------ tables
def crossing(rs, gs):
    """Largest r (scanning down from the largest sampled r) where g(r) - r changes sign from
    negative to positive, interpolated linearly in ln r; None when it does not within the range."""
    pts = sorted(zip(rs, gs), reverse=True)
    for (r1, g1), (r0, g0) in zip(pts, pts[1:]):
        d1, d0 = math.log(g1 / r1), math.log(g0 / r0)
        if d1 <= 0 < d0:
            w = d1 / (d1 - d0)
            return math.exp(math.log(r1) + w * (math.log(r0) - math.log(r1)))
    return None


def contact_model(base_caches):
    """r_B/r_A maximising the affine stiffness of the fines in contact predicted from the pores of
    the base material: K_AB ~ N_B T(r) (r_A + r_B)^2 with N_B ~ (r_A/r_B)^3 at fixed phi, and
    T(r) = touch_vol of the base skeleton (the predicted fraction of fines in contact). It
    ignores how the fines change the A-A network (K_AA)."""
    best = None
    for k in range(401):
        r = 0.12 * (1 / 0.12) ** (k / 400)
        t = mean([access(c, r)["touch_vol"] for c in base_caches])
        v = r ** -3 * (1 + r) ** 2 * t
        if best is None or v > best[0]:
            best = (v, r)
    return best[1]


PREDICTORS = (("paper", "paper 0.478 (1 - ln(nu/nu_c^0))"),
              ("paper_nu_c_mix", "paper, nu_c of the mixture at the maximum"),
              ("caging", "caging: r_B = q99 of its own A-skeleton throats"),
              ("base_body_q99", "base material: body q99"),
              ("base_body_q50", "base material: body q50 (measured r_p)"),
              ("contact_model", "fines-in-contact model on the base pores"))


def tables(a, base):
    """Per-state rows, base-skeleton rows per nu, K-maximum rows per nu, access curves."""
    A = defaultdict(lambda: defaultdict(list))
    for c in a:
        A[c["state"]["nu_nominal"]][int(c["state"]["N_B_total"])].append(c)
    B = defaultdict(list)
    for c in base:
        B[c["state"]["nu_nominal"]].append(c)
    nu_c0 = mean([c["state"]["nu_c"] for c in base])

    def qcols(prefix, xs):
        d = {f"{prefix}_q{int(round(q * 100)):02d}": quantile(xs, q) for q in QUANTILES + (0.99,)}
        d[f"{prefix}_mean"] = mean(xs)
        return d

    base_rows = []
    for nu in sorted(B):
        b, t = pooled(B[nu])
        n = sum(c["summary"]["particles"] for c in B[nu])
        r = {"nu": nu, "seeds": len(B[nu]), "bodies_per_particle": len(b) / n,
             "throats_per_particle": len(t) / n, "nu_c": mean([c["state"]["nu_c"] for c in B[nu]]),
             "paper_r_p_compressed": R_P * (1 - math.log(nu / nu_c0))}
        r.update(qcols("body", b))
        r.update(qcols("throat", t))
        base_rows.append(r)

    state_rows = []
    for nu in sorted(A):
        for n_b in sorted(A[nu]):
            for c in sorted(A[nu][n_b], key=lambda c: c["state"]["seed"]):
                s = c["state"]
                sr = s["size_ratio"]
                own = access(c, sr)
                bas = [access(cb, sr) for cb in B.get(nu, [])]
                r = {"n_b": n_b, "seed": int(s["seed"]), "nu": nu, "size_ratio": sr, "K": s["K"],
                     "K_linear": s["K_linear"] if s.get("K_linear") is not None else math.nan,
                     "nu_c": s["nu_c"], "fines_active": s["N_B"] / s["N_B_total"],
                     "bodies_per_A": len(c["bodies"]) / s["N_A_total"],
                     "throats_per_A": len(c["throats"]) / s["N_A_total"],
                     "hidden": c["summary"]["hidden"], "void_fraction": c["summary"]["void_fraction"],
                     "touch": own["touch"], "touch_vol": own["touch_vol"], "pass": own["pass"],
                     "touch_base": mean([x["touch"] for x in bas]),
                     "touch_vol_base": mean([x["touch_vol"] for x in bas]),
                     "pass_base": mean([x["pass"] for x in bas])}
                r.update(qcols("body", c["bodies"]))
                r.update(qcols("throat", c["throats"]))
                state_rows.append(r)

    kmax_rows = []
    for nu in sorted(A):
        nbs = sorted(A[nu])
        srs = [A[nu][n][0]["state"]["size_ratio"] for n in nbs]
        Ks = [mean([c["state"]["K"] for c in A[nu][n]]) for n in nbs]
        seeds = [len(A[nu][n]) for n in nbs]
        pk = peak([math.log(x) for x in srs], Ks)
        if pk is None:
            continue
        i = max(range(len(Ks)), key=lambda k: Ks[k])
        k_mono = Ks[srs.index(max(srs))] if max(srs) > 0.999 else math.nan
        local = [srs[k] for k in range(1, len(Ks) - 1) if Ks[k] > Ks[k - 1] and Ks[k] > Ks[k + 1]]
        # caging: r_B equal to the 99th percentile of the throats of its own A skeleton
        g99 = [quantile(pooled(A[nu][n])[1], 0.99) for n in nbs]
        cage = crossing(srs, g99)
        bb, bt = pooled(B[nu]) if nu in B else ([], [])
        r_meas = math.exp(pk["x_refined"]) if pk["reached"] else srs[i]
        nu_c_mix = mean([c["state"]["nu_c"] for c in A[nu][nbs[i]]])
        per_seed = []
        for seed in sorted({int(c["state"]["seed"]) for n in nbs for c in A[nu][n]}):
            pts = [(math.log(A[nu][n][0]["state"]["size_ratio"]), c["state"]["K"])
                   for n in nbs for c in A[nu][n] if c["state"]["seed"] == seed]
            ps_ = peak([x for x, _ in pts], [y for _, y in pts])
            if ps_ is not None:
                per_seed.append(f"{seed}:{math.exp(ps_['x_refined']):.3f}" if ps_["reached"]
                                else f"{seed}:<={math.exp(ps_['x_grid']):.3f}")
        kmax_rows.append({
            "nu": nu, "K_mono": k_mono, "K_max": Ks[i], "K_max_over_mono": Ks[i] / k_mono,
            "r_max_grid": srs[i], "seeds_at_max": seeds[i],
            "r_max_refined": math.exp(pk["x_refined"]) if pk["reached"] else math.nan,
            "bracket_lo": math.exp(pk["lo"]) if pk["lo"] is not None else 0.0,
            "bracket_hi": math.exp(pk["hi"]) if pk["hi"] is not None else math.nan,
            "reached": int(pk["reached"]), "r_min_sampled": min(srs),
            "local_maxima": " ".join(f"{x:.3f}" for x in local),
            "paper": R_P * (1 - math.log(nu / nu_c0)), "nu_c0": nu_c0,
            "paper_nu_c_mix": R_P * (1 - math.log(nu / nu_c_mix)), "nu_c_mix": nu_c_mix,
            "base_body_q50": quantile(bb, 0.5), "base_body_q90": quantile(bb, 0.9),
            "base_body_q99": quantile(bb, 0.99), "base_throat_q99": quantile(bt, 0.99),
            "caging": cage if cage is not None else math.nan,
            "contact_model": contact_model(B[nu]) if nu in B else math.nan,
            "r_max_per_seed": " ".join(per_seed),
            "rank_in_base_bodies": radius_quantile_inverse(bb, r_meas),
            "rank_in_base_throats": radius_quantile_inverse(bt, r_meas),
        })

    dist_rows = []
    edges = [k * DIST_BIN for k in range(int(round(DIST_MAX / DIST_BIN)) + 1)]
    for c in sorted(a + base, key=lambda c: (c["state"]["nu_nominal"], int(c["state"]["N_B_total"]),
                                             int(c["state"]["seed"]), c["key"]["species"])):
        s = c["state"]
        cdf = [access(c, e)["touch_vol"] for e in edges]
        for kind, xs in (("body", c["bodies"]), ("throat", c["throats"])):
            for lo, hi, v0, v1 in zip(edges, edges[1:], cdf, cdf[1:]):
                n = (bisect.bisect_left(xs, hi) - bisect.bisect_left(xs, lo)) / len(xs)
                v = v1 - v0 if kind == "body" else math.nan
                if n > 0 or (kind == "body" and v > 0):
                    dist_rows.append({"skeleton": c["key"]["species"], "n_b": int(s["N_B_total"]),
                                      "seed": int(s["seed"]), "nu": s["nu_nominal"], "kind": kind,
                                      "r_lo": lo, "r_hi": hi, "number": n, "volume": v})

    grid = [0.08 * (1 / 0.08) ** (k / 39) for k in range(40)]
    curve_rows = []
    for nu in sorted(B):
        for r in grid:
            acc = [access(c, r) for c in B[nu]]
            curve_rows.append({"nu": nu, "r_over_rA": r, "touch": mean([x["touch"] for x in acc]),
                               "touch_vol": mean([x["touch_vol"] for x in acc]),
                               "pass": mean([x["pass"] for x in acc])})
    return state_rows, base_rows, kmax_rows, curve_rows, dist_rows


# ------------------------------------------------------------------------------------ report
def markdown(state_rows, base_rows, kmax_rows):
    out = []
    nb = sorted({r["n_b"] for r in state_rows})
    out.append(f"States: {len(state_rows)}; N_B = {nb}; nu_c^0 = {kmax_rows[0]['nu_c0']:.4f} "
               "(monodisperse runs).\n")
    out.append("### Pores of the base material (monodisperse, all particles), radii / r_A\n")
    out.append("| nu | bodies/N | throats/N | body q10 | body q50 | body q90 | body q99 | throat q10 "
               "| throat q50 | throat q90 | throat q99 | paper r_p (1 - ln(nu/nu_c)) |")
    out.append("|" + "---|" * 12)
    for r in base_rows:
        out.append(f"| {r['nu']:.2f} | {r['bodies_per_particle']:.2f} | {r['throats_per_particle']:.2f} | "
                   + " | ".join(fmt(r[k]) for k in ("body_q10", "body_q50", "body_q90", "body_q99",
                                                     "throat_q10", "throat_q50", "throat_q90", "throat_q99"))
                   + f" | {r['paper_r_p_compressed']:.3f} |")
    srs = sorted({(r["n_b"], r["size_ratio"]) for r in state_rows})

    def grid_table(title, head, keys, sep, digits):
        """nu x mixture table; each cell joins the seed means of `keys` with `sep`."""
        out.append(title)
        out.append("| nu | " + " | ".join(head(n, x) for n, x in srs) + " |")
        out.append("|---|" + "---|" * len(srs))
        for nu in sorted({r["nu"] for r in state_rows}):
            cells = []
            for n, _ in srs:
                rr = [r for r in state_rows if r["nu"] == nu and r["n_b"] == n]
                cells.append(sep.join(fmt(mean([r[k] for r in rr]), digits) for k in keys) if rr else "")
            out.append(f"| {nu:.2f} | " + " | ".join(cells) + " |")

    grid_table("\n### A skeleton of each mixture (seed means): median body / median throat / body q90, radii / r_A\n",
               lambda n, x: f"N_B={n} (r_B/r_A={x:.3f})", ("body_q50", "throat_q50", "body_q90"), " / ", 3)
    grid_table("\n### Fines: measured fraction in contact (non-rattler) | touch_vol, base | touch_vol, own | pass, own\n",
               lambda n, x: f"r_B/r_A={x:.3f}", ("fines_active", "touch_vol_base", "touch_vol", "pass"), " \\| ", 2)
    out.append("\nMean |pore-based fraction - measured fraction of fines in contact| over the states of each nu "
               "(r_B < r_A only):\n")
    out.append("| nu | touch_vol, base material | touch_vol, own A skeleton | touch (number), own A skeleton |")
    out.append("|---|---|---|---|")
    for nu in sorted({r["nu"] for r in state_rows}):
        rr = [r for r in state_rows if r["nu"] == nu and r["size_ratio"] < 0.999]
        out.append(f"| {nu:.2f} | " + " | ".join(fmt(mean([abs(r[k] - r["fines_active"]) for r in rr]), 3)
                                                  for k in ("touch_vol_base", "touch_vol", "touch")) + " |")
    out.append("\n### Where K is largest, r_B/r_A\n")
    out.append("| nu | K_max/K_mono | measured (grid) | measured (parabola) [bracket] | local maxima | paper r_p (1 - ln(nu/nu_c^0)) "
               "| paper, nu_c of the mixture | caging: r_B = q99 of own throats | base body q99 | base body q50 | rank of measured in base bodies |")
    out.append("|" + "---|" * 11)
    for r in kmax_rows:
        if r["reached"]:
            ref = f"{r['r_max_refined']:.3f} [{r['bracket_lo']:.3f}, {r['bracket_hi']:.3f}]"
        else:
            ref = f"< {r['bracket_hi']:.3f} (not reached: largest K at the smallest r_B sampled)"
        grid = f"{r['r_max_grid']:.3f}" + ("" if r["reached"] else " (edge)")
        if r["seeds_at_max"] < 2:
            grid += f" ({r['seeds_at_max']} seed)"
        out.append(f"| {r['nu']:.2f} | {r['K_max_over_mono']:.3f} | {grid} | {ref} | {r['local_maxima'] or '-'} | "
                   f"{r['paper']:.3f} | {r['paper_nu_c_mix']:.3f} | {fmt(r['caging']) or '< ' + fmt(r['r_min_sampled'])} | "
                   f"{r['base_body_q99']:.3f} | {r['base_body_q50']:.3f} | {r['rank_in_base_bodies']:.2f} |")
    out.append("\nPer seed (parabola, or <= the smallest r_B when not reached): "
               + "; ".join(f"nu = {r['nu']:.2f}: {r['r_max_per_seed']}" for r in kmax_rows) + ".\n")
    out.append("\n### Predictors against the measured maximum (parabola), r_B/r_A\n")
    out.append("| predictor | " + " | ".join(f"nu={r['nu']:.2f}" for r in kmax_rows)
               + " | mean abs ln(pred/meas) | nu with abs ln <= 0.1 |")
    out.append("|---|" + "---|" * (len(kmax_rows) + 2))
    meas = [r["r_max_refined"] if r["reached"] else math.nan for r in kmax_rows]
    out.append("| measured | " + " | ".join(fmt(m) if not math.isnan(m) else "not reached" for m in meas) + " | | |")
    for key, label in PREDICTORS:
        errs = [abs(math.log(r[key] / m)) for r, m in zip(kmax_rows, meas)
                if not math.isnan(m) and not math.isnan(r[key])]
        ok = [f"{r['nu']:.2f}" for r, m in zip(kmax_rows, meas)
              if not math.isnan(m) and not math.isnan(r[key]) and abs(math.log(r[key] / m)) <= 0.1]
        out.append(f"| {label} | " + " | ".join(fmt(r[key]) for r in kmax_rows)
                   + f" | {fmt(mean(errs), 2)} | {' '.join(ok) or '-'} |")
    return "\n".join(out) + "\n"


def figures(figdir, a, base, state_rows, base_rows, kmax_rows, curve_rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    nus = sorted({r["nu"] for r in state_rows})
    cmap = plt.get_cmap("viridis")
    col = {nu: cmap(k / max(1, len(nus) - 1)) for k, nu in enumerate(nus)}
    os.makedirs(figdir, exist_ok=True)

    def by_ratio(nu, key):
        """Seed means of one column of the states at nu, against r_B/r_A (ascending)."""
        rr = [r for r in state_rows if r["nu"] == nu]
        xs = sorted({r["size_ratio"] for r in rr})
        return xs, [mean([r[key] for r in rr if r["size_ratio"] == v]) for v in xs]

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(os.path.join(figdir, name), dpi=120)
        plt.close(fig)

    def lattice(ax, vertical=True):
        for name, v in LATTICE.items():
            (ax.axvline if vertical else ax.axhline)(v, color="gray", ls=":", lw=0.8)
            if vertical:
                ax.text(v, 0.99, name, rotation=90, va="top", ha="right", fontsize=7, color="gray",
                        transform=ax.get_xaxis_transform())
            else:
                ax.text(0.99, v, name, va="bottom", ha="right", fontsize=7, color="gray", clip_on=True,
                        transform=ax.get_yaxis_transform())

    # 1. distributions
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.2))
    x = [r["nu"] for r in base_rows]
    for kind, m in (("body", "o"), ("throat", "s")):
        for q, ls in (("q10", ":"), ("q50", "-"), ("q90", "--"), ("q99", "-.")):
            axs[0].plot(x, [r[f"{kind}_{q}"] for r in base_rows], ls=ls, marker=m, ms=3,
                        color="C0" if kind == "body" else "C1", label=f"{kind} {q}")
    axs[0].plot(x, [r["paper_r_p_compressed"] for r in base_rows], color="k", lw=2,
                label="paper $r_p(1-\\ln(\\nu/\\nu_c))$")
    lattice(axs[0], vertical=False)
    axs[0].set_xlabel("$\\nu$"); axs[0].set_ylabel("radius / $r_A$")
    axs[0].set_title("base material (monodisperse), pore radii", fontsize=9)
    axs[0].legend(fontsize=6, ncol=2)
    for ax, kind in ((axs[1], "body"), (axs[2], "throat")):
        for nu in nus:
            for q, ls in (("q50", "-"), ("q90", "--")):
                ax.plot(*by_ratio(nu, f"{kind}_{q}"), ls=ls, marker="o", ms=3, color=col[nu],
                        label=f"$\\nu$={nu:.2f} {q}" if q == "q50" else None)
        ax.plot([0.2, 0.6], [0.2, 0.6], color="r", lw=0.8, label="$r = r_B$")
        lattice(ax, vertical=False)
        ax.set_xscale("log"); ax.set_xlabel("$r_B/r_A$"); ax.set_ylabel("radius / $r_A$")
        ax.set_xlim(0.2, 1.05); ax.set_ylim(0.1, 0.6)
        ax.set_title(f"A skeleton of the mixtures: {kind} q50 (solid), q90 (dashed)", fontsize=9)
        ax.legend(fontsize=6)
    save(fig, "pore_study_distributions.png")

    # 2. fine access
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.2))
    for nu in nus:
        cr = [r for r in curve_rows if r["nu"] == nu]
        if not cr:
            continue
        xs = [r["r_over_rA"] for r in cr]
        axs[0].plot(xs, [r["touch_vol"] for r in cr], color=col[nu], label=f"$\\nu$={nu:.2f}")
        axs[0].plot(xs, [r["touch"] for r in cr], color=col[nu], ls=":")
        axs[0].plot(xs, [r["pass"] for r in cr], color=col[nu], lw=2.5, alpha=0.5)
    srs = sorted({r["size_ratio"] for r in state_rows})
    for v in srs:
        axs[0].axvline(v, color="r", lw=0.5, alpha=0.4)
    lattice(axs[0])
    axs[0].set_xscale("log"); axs[0].set_xlabel("$r_B/r_A$"); axs[0].set_ylabel("fraction")
    axs[0].set_title("base material: touch_vol (solid), touch (dotted), pass (thick)", fontsize=9)
    axs[0].legend(fontsize=7)
    for nu in nus:
        for key, ls, m in (("fines_active", "-", "o"), ("touch_vol", "--", "^"), ("pass", ":", "s")):
            axs[1].plot(*by_ratio(nu, key), ls=ls, marker=m, ms=3, color=col[nu],
                        label=f"$\\nu$={nu:.2f}" if key == "fines_active" else None)
    lattice(axs[1])
    axs[1].set_xscale("log"); axs[1].set_xlabel("$r_B/r_A$"); axs[1].set_ylabel("fraction")
    axs[1].set_title("mixtures: measured non-rattler fines (solid), touch_vol own (dashed), pass own (dotted)", fontsize=8)
    axs[1].legend(fontsize=7)
    for key, m, lab in (("touch_vol_base", "o", "touch_vol, base material"), ("touch_vol", "^", "touch_vol, own A skeleton"),
                        ("touch", "s", "touch (number), own A skeleton")):
        axs[2].scatter([r["fines_active"] for r in state_rows], [r[key] for r in state_rows], s=12, marker=m,
                       c=[col[r["nu"]] for r in state_rows], label=lab)
    axs[2].plot([0, 1], [0, 1], color="k", lw=0.8)
    axs[2].set_xlabel("measured fraction of fines in contact (non-rattlers)")
    axs[2].set_ylabel("pore-based fraction")
    axs[2].set_title("fines that sit in a pore and touch it: prediction vs DEM", fontsize=9)
    axs[2].legend(fontsize=7)
    save(fig, "pore_study_access.png")

    # 3. the K maximum
    fig, axs = plt.subplots(1, 2, figsize=(13, 5.6))
    for nu in nus:
        xs, K = by_ratio(nu, "K")
        km = [k for k in kmax_rows if k["nu"] == nu][0]
        y = [k / km["K_mono"] for k in K]
        axs[0].plot(xs, y, marker="o", ms=4, color=col[nu], label=f"$\\nu$={nu:.2f}")
        lx = [math.log(v) for v in xs]
        xp = math.log(km["paper"])
        j = max(k for k in range(len(lx) - 1) if lx[k] <= xp) if lx[0] <= xp < lx[-1] else None
        if j is not None:
            yp = y[j] + (y[j + 1] - y[j]) * (xp - lx[j]) / (lx[j + 1] - lx[j])
            axs[0].plot([km["paper"]], [yp], marker="v", color=col[nu], ms=9, mec="r")
        xm = km["r_max_refined"] if km["reached"] else km["r_max_grid"]
        axs[0].plot([xm], [km["K_max_over_mono"]], marker="*", ms=12, color=col[nu], mec="k")
    lattice(axs[0])
    axs[0].set_xscale("log"); axs[0].set_xlabel("$r_B/r_A$"); axs[0].set_ylabel("$K / K(r_B = r_A)$")
    axs[0].set_title("K (seed mean); star: measured maximum (parabola);\ntriangle: paper's $r_B = r_p(1-\\ln(\\nu/\\nu_c))$ on the curve", fontsize=9)
    axs[0].legend(fontsize=7)
    ax = axs[1]
    x = [k["nu"] for k in kmax_rows]
    for k in kmax_rows:
        if k["reached"]:
            ax.errorbar([k["nu"]], [k["r_max_refined"]], yerr=[[k["r_max_refined"] - k["bracket_lo"]],
                        [k["bracket_hi"] - k["r_max_refined"]]], fmt="*", ms=12, color="k", capsize=3)
        else:
            ax.annotate("", xy=(k["nu"], k["r_max_grid"] * 0.8), xytext=(k["nu"], k["r_max_grid"]),
                        arrowprops=dict(arrowstyle="->", color="k"))
            ax.plot([k["nu"]], [k["r_max_grid"]], marker="*", ms=12, color="white", mec="k")
        for lm in k["local_maxima"].split():
            ax.plot([k["nu"]], [float(lm)], marker="o", mfc="none", color="k", ms=8)
    ax.plot([], [], "k*", ms=10, label="measured K max (filled: parabola, bars: neighbours; open: smallest $r_B$ sampled, not reached)")
    ax.plot([], [], "ko", mfc="none", label="interior local maximum (grid)")
    ax.plot(x, [k["paper"] for k in kmax_rows], "r-", lw=2, label="paper $0.478(1-\\ln(\\nu/\\nu_c^0))$")
    ax.plot(x, [k["paper_nu_c_mix"] for k in kmax_rows], "r--", label="paper, $\\nu_c$ of the mixture at the max")
    ax.plot(x, [k["caging"] for k in kmax_rows], "b-o", ms=4, label="caging: $r_B$ = q99 of its own A-skeleton throats")
    ax.plot(x, [k["base_body_q99"] for k in kmax_rows], "g-s", ms=4, label="base material body q99")
    ax.plot(x, [k["base_body_q50"] for k in kmax_rows], "g:", label="base material body q50 (measured $r_p$)")
    ax.plot(x, [k["contact_model"] for k in kmax_rows], "m-^", ms=4, label="fines-in-contact model on the base pores")
    lattice(ax, vertical=False)
    ax.set_xlabel("$\\nu$"); ax.set_ylabel("$r_B/r_A$ of the K maximum"); ax.set_ylim(0.1, 0.8)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    save(fig, "pore_study_kmax.png")


DOC_BLOCKS = {  # marker in the document -> headings of report.md whose tables it holds
    "base": ("### Pores of the base material",),
    "fines": ("### Fines: measured fraction",),
    "kmax": ("### Where K is largest", "### Predictors against the measured maximum"),
}


def update_doc(path, md):
    """Replaces the text between <!-- pore_study:NAME --> and <!-- /pore_study:NAME --> in
    `path` by the tables of the report sections listed in DOC_BLOCKS[NAME]."""
    parts = {}
    for chunk in ("\n" + md).split("\n### ")[1:]:
        head, _, body = chunk.partition("\n")
        parts["### " + head] = body.strip("\n")
    with open(path) as f:
        doc = f.read()
    for name, heads in DOC_BLOCKS.items():
        begin, end = f"<!-- pore_study:{name} -->", f"<!-- /pore_study:{name} -->"
        if begin not in doc or end not in doc:
            print(f"pore_study: {path} has no {begin} ... {end}; not updated", file=sys.stderr)
            continue
        bodies = [b for h in heads for k, b in parts.items() if k.startswith(h)]
        i, j = doc.index(begin) + len(begin), doc.index(end)
        doc = doc[:i] + "\n" + "\n\n".join(bodies) + "\n" + doc[j:]
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(doc)
    os.replace(tmp, path)


def report(args, a, base):
    state_rows, base_rows, kmax_rows, curve_rows, dist_rows = tables(a, base)
    write_csv(os.path.join(args.data, "distributions.csv"), dist_rows, list(dist_rows[0]))
    write_csv(os.path.join(args.data, "states.csv"), state_rows, list(state_rows[0]))
    write_csv(os.path.join(args.data, "base.csv"), base_rows, list(base_rows[0]))
    write_csv(os.path.join(args.data, "kmax.csv"), kmax_rows, list(kmax_rows[0]))
    write_csv(os.path.join(args.data, "access_base.csv"), curve_rows, list(curve_rows[0]))
    md = markdown(state_rows, base_rows, kmax_rows)
    with open(os.path.join(args.data, "report.md"), "w") as f:
        f.write(md)
    print(md)
    if args.doc:
        update_doc(args.doc, md)
    if not args.no_figures:
        figures(args.figures, a, base, state_rows, base_rows, kmax_rows, curve_rows)


# ------------------------------------------------------------------------------------ collect
def collect(args):
    """Analyses (or loads from the cache) every finished state. Returns (A caches, base caches)."""
    states = find_states(args.runs, args.settle)
    a, base = [], []
    for i, (h5, js) in enumerate(states):
        with open(js) as f:
            state = json.load(f)
        run = os.path.basename(os.path.dirname(h5))
        stem = os.path.basename(h5)[:-3]
        cdir = os.path.join(args.cache, "states", run)
        a.append(analyse(args.granmix, h5, "A", state, os.path.join(cdir, stem + ".A.json")))
        if abs(state["size_ratio"] - 1) < 1e-9:
            base.append(analyse(args.granmix, h5, "all", state, os.path.join(cdir, stem + ".all.json")))
    print(f"{len(states)} finished states ({len(base)} monodisperse) in {args.runs}", file=sys.stderr)
    return a, base


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default="runs/paper/runs")
    ap.add_argument("--cache", default="runs/pores-study")
    ap.add_argument("--granmix", default=os.environ.get("GRANMIX", "build/release/granmix"))
    ap.add_argument("--data", default="docs/data/pores")
    ap.add_argument("--figures", default="docs/figures")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--settle", type=float, default=60,
                    help="skip states whose files changed in the last SETTLE s (still being written)")
    ap.add_argument("--doc", help="markdown file whose <!-- pore_study:NAME --> blocks get the tables")
    args = ap.parse_args()
    a, base = collect(args)
    report(args, a, base)


if __name__ == "__main__":
    main()
