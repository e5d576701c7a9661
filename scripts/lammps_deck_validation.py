#!/usr/bin/python3
"""granmix's protocol on LAMMPS (granmix lammps-deck) against granmix's own runs.

For each N_B (default: the paper's 50 and 1500, examples/paper.toml) and seed (default 1):
  1. `granmix lammps-deck CONFIG --n-b N --seed S --out WORK/nbN` writes in.paper_nbN and gas.data
     (granmix's own gas of that seed);
  2. `mpirun -np NP lmp -in in.paper_nbN` runs it in WORK/nbN (skipped when done.txt is there:
     finished runs are kept, so the script resumes; an unfinished run starts again);
  3. each relaxed state_<nu>.data goes through `granmix import-lammps` (the material from the
     file's title record), `granmix analyze` (C*), `granmix modulus` (granmix's own perturbation
     K of the LAMMPS state) and `granmix certify` (the KINSOL certificate, when built in);
  4. nu_c is read off the deck's p-V samples of the unloading (pv_unload.txt) as granmix reads
     its own (src/protocol/pv_curve.cpp: the first crossing of p_n = 1e-5, interpolated
     linearly), K is the deck's perturbation probe (state_<nu>.txt);
  5. the rows are compared with granmix's committed results of the same mixtures
     (docs/data/paper/states.csv, seeds 1 and 2: the seed scatter) and written to
     docs/data/lammps_deck/compare.csv (one row per state).

usage: /usr/bin/python3 scripts/lammps_deck_validation.py [--build build/release] [--work runs/lammps_deck]
         [--n-b 50 1500] [--seeds 1 [2]] [--np 2] [--config examples/paper.toml]
         [--table docs/data/lammps_deck/compare.csv] [--no-run]
(seed 1 runs in WORK/nbN, seed S > 1 in WORK/nbN_seedS; each row is compared with granmix's run
of the same seed, the same gas)
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THRESHOLD = 1e-5  # kJammingThreshold (include/granmix/pv_curve.hpp)


def sh(cmd, cwd=None, log=None):
    p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if log:
        with open(log, "a") as f:
            f.write(p.stdout)
    if p.returncode != 0:
        sys.exit("command failed (%d): %s\n%s" % (p.returncode, " ".join(cmd), p.stdout[-3000:]))
    return p.stdout


def mpirun_prefix(np_):
    if np_ <= 1:
        return []
    exe = shutil.which("mpirun")
    if not exe:
        sys.exit("mpirun not found (Debian: mpi-default-bin); use --np 1 for a serial run")
    pre = [exe]
    if os.geteuid() == 0:
        pre.append("--allow-run-as-root")
    return pre + ["-np", str(np_)]


def nu_c_of(pv_path):
    """First crossing of p_n below THRESHOLD on the unloading samples, interpolated linearly."""
    prev = None
    for line in open(pv_path):
        if line.startswith("#") or not line.strip():
            continue
        _step, _t, nu, _p, pn = (float(x) for x in line.split())
        if prev is not None and prev[1] >= THRESHOLD and pn < THRESHOLD:
            t = (prev[1] - THRESHOLD) / (prev[1] - pn)
            return prev[0] + t * (nu - prev[0])
        prev = (nu, pn)
    return float("nan")


def probe(path):
    rows = [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
    nu, p0, p1, dnu, pn, k, contacts = (float(x) for x in rows[-1])
    return {"nu": nu, "P": p0, "p_n": pn, "K": k, "contacts": contacts}


def granmix_rows(n_b):
    out = {}
    with open(os.path.join(ROOT, "docs", "data", "paper", "states.csv")) as f:
        for r in csv.DictReader(f):
            if int(r["N_B_total"]) == n_b:
                out[(int(r["seed"]), "%.4f" % float(r["nu_nominal"]))] = r
    return out


def run_one(args, n_b, seed):
    work = os.path.join(args.work, "nb%d" % n_b if seed == 1 else "nb%d_seed%d" % (n_b, seed))
    name = "paper_nb%d" % n_b
    done = os.path.join(work, "done.txt")
    if not os.path.exists(done):
        if args.no_run:
            print("%s: not finished (--no-run), left out" % work)
            return None
        os.makedirs(work, exist_ok=True)
        sh([args.granmix, "lammps-deck", args.config, "--out", work, "--name", name, "--n-b", str(n_b),
            "--seed", str(seed)])
        t0 = time.time()
        env_cmd = mpirun_prefix(args.np) + [args.lmp, "-nocite", "-in", "in." + name, "-log", "log.lammps",
                                            "-screen", "none"]
        print("nb%d: running %s in %s" % (n_b, " ".join(env_cmd), work), flush=True)
        p = subprocess.run(env_cmd, cwd=work, env=dict(os.environ, OMP_NUM_THREADS="1"))
        if p.returncode != 0 or not os.path.exists(done):
            sys.exit("nb%d: LAMMPS failed (%d): see %s" % (n_b, p.returncode, os.path.join(work, "log.lammps")))
        with open(os.path.join(work, "wall_seconds.txt"), "w") as f:
            f.write("%.1f %d\n" % (time.time() - t0, args.np))
    wall, nprocs = "", ""
    if os.path.exists(os.path.join(work, "wall_seconds.txt")):
        words = open(os.path.join(work, "wall_seconds.txt")).read().split()
        wall, nprocs = words[0], (words[1] if len(words) > 1 else "")
    nu_c = nu_c_of(os.path.join(work, "pv_unload.txt"))
    ref = granmix_rows(n_b)
    rows = []
    for f in sorted(os.listdir(work)):
        if not (f.startswith("state_") and f.endswith(".data")):
            continue
        tag = f[len("state_"):-len(".data")]
        h5 = os.path.join(work, "state_%s.h5" % tag)
        sh([args.granmix, "import-lammps", os.path.join(work, f), "--out", h5])
        a = json.loads(sh([args.granmix, "analyze", h5]).strip().splitlines()[-1])
        # the KINSOL certificate of the imported state (builds with SUNDIALS)
        c = subprocess.run([args.granmix, "certify", h5], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        certified = json.loads(c.stdout.strip().splitlines()[-1]).get("converged") if c.returncode == 0 else None
        pr = probe(os.path.join(work, "state_%s.txt" % tag))
        # granmix's own perturbation K of the imported LAMMPS state: the probe checked
        m = json.loads(sh([args.granmix, "modulus", h5, "--config", args.config, "--method", "perturbation"])
                       .strip().splitlines()[-1])
        g1, g2 = ref.get((1, tag)), ref.get((2, tag))
        row = {"N_B": n_b, "size_ratio": "%.4f" % a.get("size_ratio", float("nan")) if "size_ratio" in a else "",
               "nu": tag, "seed": seed,
               "nu_c_lammps": "%.4f" % nu_c, "C_star_lammps": "%.4f" % a["C_star"], "K_lammps": "%.4f" % pr["K"],
               "K_granmix_on_lammps_state": "%.4f" % m["K_perturbation"],
               "p_n_lammps": "%.5f" % pr["p_n"], "lammps_np": nprocs, "lammps_wall_s": wall,
               "certified": "" if certified is None else ("yes" if certified else "no")}
        for key, col in (("nu_c", "nu_c"), ("C_star", "C_star"), ("K", "K")):
            v1 = float(g1[col]) if g1 else float("nan")
            v2 = float(g2[col]) if g2 else float("nan")
            row[key + "_granmix_s1"] = "%.4f" % v1
            row[key + "_granmix_s2"] = "%.4f" % v2
        row["granmix_wall_s"] = granmix_wall(n_b, seed)
        rows.append(row)
    add_scatter(rows)
    return rows


def granmix_wall(n_b, seed):
    with open(os.path.join(ROOT, "docs", "data", "paper", "timings.csv")) as f:
        for r in csv.DictReader(f):
            if int(r["n_b"]) == n_b and int(r["seed"]) == seed:
                return "%.1f" % float(r["wall_s"])
    return ""


def add_scatter(rows):
    """The seed scatter of a mixture: the largest relative difference between granmix's two
    seeds over its states (as docs/validation.md quotes it); the LAMMPS run is within it when
    its relative difference to granmix's run of the same seed (the same gas) is not larger."""
    for key in ("C_star", "K"):
        rel_seed = [abs(float(r[key + "_granmix_s2"]) / float(r[key + "_granmix_s1"]) - 1) for r in rows]
        scatter = max(rel_seed) if rel_seed else float("nan")
        for r in rows:
            d = float(r[key + "_lammps"]) / float(r[key + "_granmix_s%d" % r["seed"]]) - 1
            r[key + "_rel_diff"] = "%.4f" % d
            r[key + "_seed_scatter"] = "%.4f" % scatter
            r[key + "_within"] = "yes" if abs(d) <= scatter else "no"
    for r in rows:
        d = float(r["nu_c_lammps"]) - float(r["nu_c_granmix_s%d" % r["seed"]])
        r["nu_c_diff"] = "%.4f" % d
        r["nu_c_within_0.003"] = "yes" if abs(d) <= 0.003 else "no"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    ap.add_argument("--work", default=os.path.join(ROOT, "runs", "lammps_deck"))
    ap.add_argument("--config", default=os.path.join(ROOT, "examples", "paper.toml"))
    ap.add_argument("--n-b", type=int, nargs="+", default=[50, 1500])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1], choices=[1, 2],
                    help="seeds of granmix's committed runs (1 and 2 up to N_B = 4000)")
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--table", default=os.path.join(ROOT, "docs", "data", "lammps_deck", "compare.csv"))
    ap.add_argument("--no-run", action="store_true", help="only compare the runs that are finished")
    args = ap.parse_args()
    args.granmix = os.path.join(args.build, "granmix")
    if not os.path.exists(args.granmix):
        sys.exit("no granmix at %s (build first, or --build)" % args.granmix)
    if not shutil.which(args.lmp):
        sys.exit("%s not found (Debian package lammps; scripts/setup with GRANMIX_WITH_LAMMPS=1)" % args.lmp)
    rows = []
    for n_b in args.n_b:
        for seed in args.seeds:
            r = run_one(args, n_b, seed)
            if r:
                rows += r
    if not rows:
        sys.exit("no finished run to compare")
    cols = ["N_B", "nu", "seed", "nu_c_lammps", "nu_c_granmix_s1", "nu_c_granmix_s2", "nu_c_diff", "nu_c_within_0.003",
            "C_star_lammps", "C_star_granmix_s1", "C_star_granmix_s2", "C_star_rel_diff", "C_star_seed_scatter",
            "C_star_within", "K_lammps", "K_granmix_on_lammps_state", "K_granmix_s1", "K_granmix_s2", "K_rel_diff",
            "K_seed_scatter", "K_within", "p_n_lammps", "certified", "lammps_np", "lammps_wall_s", "granmix_wall_s"]
    os.makedirs(os.path.dirname(args.table), exist_ok=True)
    tmp = args.table + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in sorted(rows, key=lambda r: (r["N_B"], r["seed"], -float(r["nu"]))):
            w.writerow(r)
    os.replace(tmp, args.table)
    print(open(args.table).read())


if __name__ == "__main__":
    main()
