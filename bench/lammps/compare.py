#!/usr/bin/python3
"""granmix against LAMMPS on the same packed states with the same physics.

Runs Debian's `lmp` (one process, one thread, the peer's in.bench / common.lmp settings from
../shared/peers/lammps/, data files gunzipped into a temporary directory) and `granmix step`
(on the same states after `granmix import-lammps`), alternating, for
  W1: 1050 monodisperse spheres at nu = 0.82 (LAMMPS neighbor style bin),
  W2: 1000 A + 22500 B (r_B/r_A = 0.1305) at nu = 0.82 (LAMMPS neighbor style multi),
and then the same mixtures during isotropic compression at the protocol's strain rate
(edot_v t_c(AA) = 1e-4: LAMMPS `fix deform ... trate` via bench/lammps/in.compress, granmix via
build/.../bench/bench_compress), both starting from the same relaxed packing at nu_0 = 0.64
(the protocol's loading branch; made by bench_compress --make-state, given to LAMMPS through
`granmix export-lammps`). Prints ns per particle-step of each program per round, the
medians and the ratio LAMMPS / granmix; the last line is a JSON summary.

Timing: each program's own timer of the stepping loop (LAMMPS "Loop time", granmix
"seconds"), wall clock. On a shared machine the script also reports CPU-time figures: the
child process CPU time (getrusage) of an N-step run minus that of a 0-step run of the same
setup, divided by N x particles.

usage: /usr/bin/python3 bench/lammps/compare.py [--build build/engine] [--rounds 3]
         [--steps-w1 10000] [--steps-w2 3000] [--compress-steps-w1 20000]
         [--compress-steps-w2 6000] [--no-compress] [--only W1|W2] [--keep]
"""
import argparse
import gzip
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PEER = os.path.normpath(os.path.join(ROOT, "..", "shared", "peers", "lammps"))

WORKLOADS = {
    "W1": {"data": "packed_w1.data", "rmin": "1.5e-3", "nstyle": "bin", "what": "1050 monodisperse", "nb": 50},
    "W2": {"data": "packed_w2.data", "rmin": "1.957434e-4", "nstyle": "multi", "what": "1000 A + 22500 B",
           "nb": 22500},
}
TARGET = {"W1": 5.0, "W2": 3.0, "compress": 3.0}


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(cmd, cwd, env=None):
    c0, t0 = child_cpu(), time.time()
    p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit("command failed (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout[-2000:], p.stderr[-2000:]))
    return p.stdout, child_cpu() - c0, time.time() - t0


LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
CPU = re.compile(r"([0-9.]+)% CPU use with")
BUILDS = re.compile(r"Neighbor list builds = (\d+)")


def lammps(args, tmp, inp, wl, nsteps, log, data=None):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    w = WORKLOADS[wl]
    cmd = [args.lmp, "-nocite", "-in", inp, "-var", "data", data or w["data"], "-var", "rmin", w["rmin"],
           "-var", "nstyle", w["nstyle"], "-var", "nwarm", str(args.nwarm), "-var", "nsteps", str(nsteps),
           "-log", log, "-screen", "none"]
    _, cpu, _ = run(cmd, tmp, env)
    text = open(os.path.join(tmp, log)).read()
    loops = LOOP.findall(text)
    sec, procs, steps, atoms = loops[-1]
    cpus = CPU.findall(text)
    builds = BUILDS.findall(text)
    return {"seconds": float(sec), "steps": int(steps), "atoms": int(atoms), "procs": int(procs),
            "cpu_percent": float(cpus[-1]) if cpus else None, "rebuilds": int(builds[-1]) if builds else None,
            "process_cpu": cpu}


def granmix_json(out):
    return json.loads(out.strip().splitlines()[-1])


def measure_static(args, tmp, wl, nsteps, rnd):
    """One round of W1 or W2 static: LAMMPS and granmix, order alternating by round."""
    res = {}
    order = ["lammps", "granmix"] if rnd % 2 == 0 else ["granmix", "lammps"]
    h5 = os.path.join(tmp, wl + ".h5")
    for prog in order:
        if prog == "lammps":
            a = lammps(args, tmp, "in.bench", wl, nsteps, "%s_r%d.log" % (wl, rnd))
            z = lammps(args, tmp, "in.bench", wl, 0, "%s_r%d_zero.log" % (wl, rnd))
            res["lammps"] = {
                "ns": a["seconds"] * 1e9 / (a["steps"] * a["atoms"]),
                "cpu_ns": (a["process_cpu"] - z["process_cpu"]) * 1e9 / (a["steps"] * a["atoms"]),
                "cpu_percent": a["cpu_percent"], "rebuilds": a["rebuilds"]}
        else:
            skin = ["--skin", str(args.granmix_skin)] if args.granmix_skin is not None else []
            out, cpu, _ = run([args.granmix, "step", h5, "--steps", str(nsteps)] + skin, tmp)
            j = granmix_json(out)
            _, cpu0, _ = run([args.granmix, "step", h5, "--steps", "0"] + skin, tmp)
            res["granmix"] = {
                "ns": j["ns_per_particle_step"],
                "cpu_ns": (cpu - cpu0) * 1e9 / (nsteps * j["particles"]),
                "rebuilds": j.get("neighbor_rebuilds"), "contacts": j.get("contacts")}
    return res


def measure_compress(args, tmp, wl, nsteps, rnd):
    res = {}
    order = ["lammps", "granmix"] if rnd % 2 == 0 else ["granmix", "lammps"]
    h5 = os.path.join(tmp, "c_%s.h5" % wl)
    for prog in order:
        if prog == "lammps":
            a = lammps(args, tmp, "in.compress", wl, nsteps, "c%s_r%d.log" % (wl, rnd), "c_%s.data" % wl)
            z = lammps(args, tmp, "in.compress", wl, 0, "c%s_r%d_zero.log" % (wl, rnd), "c_%s.data" % wl)
            res["lammps"] = {
                "ns": a["seconds"] * 1e9 / (a["steps"] * a["atoms"]),
                "cpu_ns": (a["process_cpu"] - z["process_cpu"]) * 1e9 / (a["steps"] * a["atoms"]),
                "cpu_percent": a["cpu_percent"], "rebuilds": a["rebuilds"]}
        else:
            cmd = [args.bench_compress, h5, "--steps", str(nsteps), "--warm", str(args.nwarm)]
            out, cpu, _ = run(cmd, tmp)
            j = granmix_json(out)
            res["granmix"] = {"ns": j["ns_per_particle_step"], "cpu_ns": j["cpu_ns_per_particle_step"],
                              "rebuilds": j["neighbor_rebuilds"], "nu_end": j["nu_end"]}
    return res


def summarize(name, rounds, target):
    lam = [r["lammps"]["ns"] for r in rounds]
    gra = [r["granmix"]["ns"] for r in rounds]
    lamc = [r["lammps"]["cpu_ns"] for r in rounds]
    grac = [r["granmix"]["cpu_ns"] for r in rounds]
    ratios = [l / g for l, g in zip(lam, gra)]
    s = {
        "lammps_ns": statistics.median(lam), "granmix_ns": statistics.median(gra),
        "lammps_ns_min": min(lam), "granmix_ns_min": min(gra),
        "ratio_median": statistics.median(ratios), "ratio_best": min(lam) / min(gra),
        "lammps_cpu_ns": statistics.median(lamc), "granmix_cpu_ns": statistics.median(grac),
        "ratio_cpu": statistics.median(lamc) / statistics.median(grac),
        "target": target, "rounds": rounds,
    }
    s["meets_target"] = s["ratio_median"] >= target
    print("%-12s LAMMPS %8.1f ns (min %6.1f, cpu %6.1f) | granmix %7.1f ns (min %6.1f, cpu %6.1f) | "
          "ratio %5.2f (best/best %5.2f, cpu %5.2f) target >= %.0fx: %s" % (
              name, s["lammps_ns"], s["lammps_ns_min"], s["lammps_cpu_ns"], s["granmix_ns"], s["granmix_ns_min"],
              s["granmix_cpu_ns"], s["ratio_median"], s["ratio_best"], s["ratio_cpu"], target,
              "yes" if s["meets_target"] else "NO"))
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "engine"), help="granmix build directory")
    ap.add_argument("--granmix", help="granmix executable (default BUILD/granmix)")
    ap.add_argument("--bench-compress", help="bench_compress executable (default BUILD/bench/bench_compress)")
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--nwarm", type=int, default=200)
    ap.add_argument("--steps-w1", type=int, default=10000)
    ap.add_argument("--steps-w2", type=int, default=3000)
    ap.add_argument("--compress-steps-w1", type=int, default=20000)
    ap.add_argument("--compress-steps-w2", type=int, default=6000)
    ap.add_argument("--no-compress", action="store_true")
    ap.add_argument("--only", choices=["W1", "W2"])
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory (logs)")
    ap.add_argument("--granmix-skin", type=float,
                    help="Verlet skin of granmix step in units of r_min (default: granmix's 0.4; "
                         "LAMMPS' peer settings use 0.2: pass 0.2 for equal list settings; static runs only)")
    args = ap.parse_args()
    args.granmix = os.path.abspath(args.granmix or os.path.join(args.build, "granmix"))
    args.bench_compress = os.path.abspath(args.bench_compress or os.path.join(args.build, "bench", "bench_compress"))
    for exe in [args.granmix] + ([] if args.no_compress else [args.bench_compress]):
        if not os.path.exists(exe):
            sys.exit("not found: %s (build it first, see docs/performance.md)" % exe)
    if shutil.which(args.lmp) is None:
        sys.exit("LAMMPS executable '%s' not found (apt-get install lammps)" % args.lmp)

    tmp = tempfile.mkdtemp(prefix="granmix_vs_lammps_")
    try:
        for f in ["in.bench", "common.lmp"]:
            shutil.copy(os.path.join(PEER, f), tmp)
        shutil.copy(os.path.join(HERE, "in.compress"), tmp)
        wls = [args.only] if args.only else ["W1", "W2"]
        for wl in wls:
            data = WORKLOADS[wl]["data"]
            with gzip.open(os.path.join(PEER, data + ".gz"), "rb") as src, open(os.path.join(tmp, data), "wb") as dst:
                shutil.copyfileobj(src, dst)
            # LAMMPS' write_data records no material: the peer's physics (common.lmp) as options
            run([args.granmix, "import-lammps", os.path.join(tmp, data), "--out", os.path.join(tmp, wl + ".h5"),
                 "--law", "linear", "--stiffness", "5e8", "--viscosity", "1", "--background-viscosity", "0.1"], tmp)
        if not args.no_compress:
            # compression starts from a relaxed packing of the same mixture at nu_0 = 0.64 (where
            # the protocol's loading starts), made by the engine and cached in the build tree
            for wl in wls:
                h5 = os.path.join(tmp, "c_%s.h5" % wl)
                run([args.bench_compress, "--make-state", str(WORKLOADS[wl]["nb"]), "--nu", "0.64", "--out", h5], tmp)
                run([args.granmix, "export-lammps", h5, "--out", os.path.join(tmp, "c_%s.data" % wl)], tmp)
        lv = subprocess.run([args.lmp, "-h"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout
        m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.*)", lv)
        print("LAMMPS: %s; granmix: %s; %d rounds, alternating; ns per particle-step" % (
            m.group(1).strip() if m else "?", args.granmix, args.rounds))
        print("machine: %s, load average %s" % (os.uname().machine, " ".join("%.2f" % x for x in os.getloadavg())))
        summary = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "loadavg_start": os.getloadavg()}
        steps = {"W1": args.steps_w1, "W2": args.steps_w2}
        csteps = {"W1": args.compress_steps_w1, "W2": args.compress_steps_w2}
        for wl in wls:
            rounds = []
            for r in range(args.rounds):
                res = measure_static(args, tmp, wl, steps[wl], r)
                rounds.append(res)
                print("  %s static round %d: LAMMPS %.1f ns (%s%% CPU, %s builds), granmix %.1f ns (%s rebuilds)" % (
                    wl, r + 1, res["lammps"]["ns"], res["lammps"]["cpu_percent"], res["lammps"]["rebuilds"],
                    res["granmix"]["ns"], res["granmix"]["rebuilds"]), flush=True)
            summary[wl] = summarize("%s static" % wl, rounds, TARGET[wl])
        if not args.no_compress:
            for wl in wls:
                rounds = []
                for r in range(args.rounds):
                    res = measure_compress(args, tmp, wl, csteps[wl], r)
                    rounds.append(res)
                    print("  %s compress round %d: LAMMPS %.1f ns (%s builds), granmix %.1f ns (%s rebuilds, nu %.5f)" % (
                        wl, r + 1, res["lammps"]["ns"], res["lammps"]["rebuilds"], res["granmix"]["ns"],
                        res["granmix"]["rebuilds"], res["granmix"]["nu_end"]), flush=True)
                summary[wl + "_compress"] = summarize("%s compress" % wl, rounds, TARGET["compress"])
        summary["loadavg_end"] = os.getloadavg()
        print(json.dumps(summary))
    finally:
        if args.keep:
            print("logs kept in", tmp, file=sys.stderr)
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
