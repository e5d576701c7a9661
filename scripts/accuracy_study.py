#!/usr/bin/python3
"""The speed/accuracy trade of the protocol's shortcuts, from paired runs (docs/accuracy.md).

For each system and each seed, one run at the reference settings (the defaults of
docs/user-guide.md, i.e. the paper's protocol) and one run per shortcut value, one setting
changed at a time. The same seeds at every setting: a shortcut's shift is the mean over seeds of
the paired relative difference (x - x_ref) / |x_ref| (for the rattler fraction, which can be 0,
the difference x - x_ref) and its standard error the standard
deviation of those differences over sqrt(n_seeds). MD is chaotic, so any change of a setting
gives a different packing: the skin, which has no physical effect, is the control whose shift
must be zero within its error. Where a quantity has a chaos-free measure it is taken too: the
bulk-modulus method compares K_linear with K_perturbation on the very same relaxed states of the
reference runs. N (`mixture.n_a`, N_B scaled with it) cannot be paired: its shift is the
difference of the means, with the two standard errors combined.

    /usr/bin/python3 scripts/accuracy_study.py [--out runs/accuracy_study] [--systems mono,mix]
        [--seeds 10] [--jobs 2] [--bin build/release/granmix] [--report-only]
        [--csv docs/data/accuracy/trade.csv]

Resumable, on one frozen copy of the binary (scripts/study_runner.py). Seeds are worked through
in order, every setting of a seed before the next seed, so an interrupted study has complete
pairs. Progress (runs done, rate, ETA) goes to stderr and to OUT/study.log. The report writes
CSV (one row per system, setting, value, quantity; the quantities averaged over the states' nu)
and CSV with _by_nu (one row per nu as well).
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import study_runner  # noqa: E402
from study_runner import mean_se, median, read_run  # noqa: E402

# system -> [mixture] keys. mono: the paper's monodisperse reference (r_B = r_A); mix: the
# smallest size ratio this study affords with 10 seeds, where dt and mass scaling matter most.
SYSTEMS = {
    "mono": {"n_a": 1000, "n_b": 50, "phi": 0.05},
    "mix": {"n_a": 1000, "n_b": 400, "phi": 0.05},
}
NU_STATES = [0.69, 0.72, 0.75, 0.78, 0.80, 0.82]

# setting -> (config section, key, [values]); the reference is the default (docs/user-guide.md).
SETTINGS = [
    ("dt_fraction", "protocol", "dt_fraction", [0.01, 0.05, 0.1]),  # default 0.02 (t_c/50)
    ("relax_force_tol", "protocol", "relax_force_tol", [1e-8, 1e-5, 1e-4]),  # default 1e-6
    ("strain_rate_tc", "protocol", "strain_rate_tc", [5e-5, 2e-4, 4e-4]),  # default 1e-4
    ("mass_scaling", "protocol", "mass_scaling", [10, 100]),  # default 1; only where N_B particles are fines
    ("relax_method", "protocol", "relax_method", ["damped"]),  # default "fire"
    ("skin", "protocol", "skin", [0.2, 1.0]),  # default 0.4: the control, no physical effect
    ("n_a", "mixture", "n_a", [500]),  # default 1000, N_B scaled with it: unpaired
    # protocol.preset: its shortcuts together, written out as the keys it sets (resolved by the
    # --bin binary's `granmix config`, so that the study's frozen binary need not know presets)
    ("preset", "protocol", "preset", ["fast", "draft"]),
]
PRESET_KEYS = ("dt_fraction", "relax_force_tol", "strain_rate_tc")
_presets = {}


def preset_lines(name):
    """The [protocol] lines of the preset `name`, as `granmix config` resolves it."""
    if name not in _presets:
        with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
            f.write('[protocol]\npreset = "%s"\n' % name)
        try:
            out = subprocess.run([BIN[0], "config", f.name], capture_output=True, text=True, check=True).stdout
        finally:
            os.unlink(f.name)
        section, lines = None, []
        for line in out.splitlines():
            if line.startswith("["):
                section = line.strip()
            elif section == "[protocol]" and line.split(" = ")[0] in PRESET_KEYS:
                lines.append(line)
        if len(lines) != len(PRESET_KEYS):
            sys.exit("accuracy_study: `granmix config` did not resolve preset %r (got %s)" % (name, lines))
        _presets[name] = lines
    return _presets[name]


BIN = ["build/release/granmix"]
REFERENCE = {"dt_fraction": 0.02, "relax_force_tol": 1e-6, "strain_rate_tc": 1e-4, "mass_scaling": 1,
             "relax_method": "fire", "skin": 0.4, "n_a": 1000, "bulk_modulus": "perturbation"}
QUANTITIES = ["K", "p", "C_star", "nu_star", "rattler_fraction", "nu_c"]


def settings_for(system):
    for name, section, key, values in SETTINGS:
        if name == "mass_scaling" and system == "mono":
            continue  # r_B = r_A: nothing is a fine
        for v in values:
            yield name, section, key, v


def value_text(v):
    return ('"%s"' % v) if isinstance(v, str) else repr(v)


def run_name(setting, value):
    return "reference" if setting is None else "%s_%s" % (setting, value)


def config_text(system, seed, section=None, key=None, value=None):
    mix = dict(SYSTEMS[system])
    if section == "mixture" and key == "n_a":
        mix["n_b"] = int(round(mix["n_b"] * value / mix["n_a"]))
        mix["n_a"] = value
    lines = ["# accuracy study: system %s, seed %d, %s" % (system, seed, "reference" if key is None else
                                                                     "%s = %s" % (key, value_text(value))),
             "[mixture]"]
    lines += ["%s = %s" % (k, v) for k, v in mix.items()] + ["seed = %d" % seed, "", "[protocol]",
                                                            "nu_states = [%s]" % ", ".join(map(str, NU_STATES))]
    if section == "protocol" and key == "preset":
        lines += preset_lines(value)
    elif section == "protocol":
        lines.append("%s = %s" % (key, value_text(value)))
    return "\n".join(lines) + "\n"


def tasks(systems, seeds):
    for system in systems:
        for seed in seeds:
            yield system, seed, None, None, None, None
            for setting, section, key, value in settings_for(system):
                yield system, seed, setting, section, key, value


def run_dir(out, system, setting, value, seed):
    return os.path.join(out, system, run_name(setting, value), "seed%d" % seed)


def run_all(args):
    todo = []
    for system, seed, setting, section, key, value in tasks(args.systems, args.seeds):
        todo.append(("%s %s seed %d" % (system, run_name(setting, value), seed),
                     run_dir(args.out, system, setting, value, seed), config_text(system, seed, section, key, value)))
    return study_runner.run_tasks(args.out, args.bin, todo, args.jobs, "accuracy study (%s; seeds %s)" % (
        ",".join(args.systems), ",".join(map(str, args.seeds))))


def number(r, q):
    if q == "rattler_fraction":
        tot = float(r["N_A_total"]) + float(r["N_B_total"])
        return 1.0 - (float(r["N_A"]) + float(r["N_B"])) / tot
    try:
        return float(r[q])
    except (KeyError, ValueError):
        return float("nan")


ABSOLUTE = ("rattler_fraction",)  # fractions that may be 0: their shift is x - x_ref


def rel(x, ref, q=None):
    if q in ABSOLUTE:
        return x - ref if x == x and ref == ref else float("nan")
    return (x - ref) / abs(ref) if ref == ref and ref != 0 and x == x else float("nan")


def quantity_values(rows, q):
    """Per nu, the value of q (nu_c: the run's, one value)."""
    if q == "nu_c":
        first = next(iter(rows.values()))
        return {None: number(first, q)}
    return {nu: number(r, q) for nu, r in rows.items()}


def report(args):
    out_rows, by_nu = [], []
    for system in args.systems:
        refs = {s: read_run(run_dir(args.out, system, None, None, s)) for s in args.seeds}
        refs = {s: v for s, v in refs.items() if v}
        if not refs:
            continue
        ref_cpu = median([v[1] for v in refs.values()])
        variants = [(st, v) for st, _, _, v in settings_for(system)] + [("bulk_modulus", "linear")]
        for setting, value in variants:
            if setting == "bulk_modulus":  # chaos-free: the two methods on the same states
                runs = {s: v for s, v in refs.items()}
            else:
                runs = {s: read_run(run_dir(args.out, system, setting, value, s)) for s in args.seeds}
                runs = {s: v for s, v in runs.items() if v}
            if not runs:
                continue
            if setting == "bulk_modulus":
                # the run's CPU with the linear K in place of the perturbation's
                cpus = []
                for s, (rows, cpu) in runs.items():
                    kp = sum(number(r, "K_perturbation_seconds") for r in rows.values())
                    kl = sum(number(r, "K_linear_seconds") for r in rows.values())
                    cpus.append(cpu - kp + kl)
                cpu = median(cpus)
            else:
                cpu = median([v[1] for v in runs.values()])
            for q in QUANTITIES:
                if setting == "bulk_modulus" and q != "K":
                    continue
                per_nu = {}  # nu -> list of per-seed (x, x_ref)
                for s in runs:
                    if s not in refs:
                        continue
                    xv = quantity_values(runs[s][0], "K_linear" if setting == "bulk_modulus" else q)
                    rv = quantity_values(refs[s][0], "K_perturbation" if setting == "bulk_modulus" else q)
                    for nu in xv:
                        if nu in rv:
                            per_nu.setdefault(nu, []).append((s, xv[nu], rv[nu]))
                paired = setting != "n_a"
                seed_avg = {}  # seed -> [rel over nu], for the nu-averaged row
                for nu, lst in sorted(per_nu.items(), key=lambda kv: -1 if kv[0] is None else kv[0]):
                    if paired:
                        m, se, n = mean_se([rel(x, r, q) for _, x, r in lst])
                        for s, x, r in lst:
                            seed_avg.setdefault(s, []).append(rel(x, r, q))
                    else:
                        mx, sx, n = mean_se([x for _, x, _ in lst])
                        mr, sr, _ = mean_se([r for _, _, r in lst])
                        m = rel(mx, mr, q)
                        se = math.sqrt(sx ** 2 + sr ** 2) / (1.0 if q in ABSOLUTE else abs(mr)) if mr else float("nan")
                    by_nu.append([system, setting, value, q, "" if nu is None else nu, m, se, n])
                if paired:
                    m, se, n = mean_se([sum(v) / len(v) for v in seed_avg.values() if v])
                else:
                    rows_q = [r for r in by_nu if r[:4] == [system, setting, value, q]]
                    m = sum(r[5] for r in rows_q) / len(rows_q) if rows_q else float("nan")
                    se = math.sqrt(sum(r[6] ** 2 for r in rows_q)) / len(rows_q) if rows_q else float("nan")
                    n = min(r[7] for r in rows_q) if rows_q else 0
                out_rows.append([system, setting, value, q, m, se, n, cpu, ref_cpu / cpu if cpu else float("nan")])
    fmt = lambda x: ("%.6g" % x) if isinstance(x, float) else str(x)
    header = ["system", "setting", "value", "quantity", "shift", "stderr", "n_seeds", "cpu_s", "speedup"]
    os.makedirs(os.path.dirname(os.path.abspath(args.csv)), exist_ok=True)
    with open(args.csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in out_rows:
            w.writerow([fmt(x) for x in r])
    by_nu_path = args.csv[:-4] + "_by_nu.csv" if args.csv.endswith(".csv") else args.csv + "_by_nu"
    with open(by_nu_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["system", "setting", "value", "quantity", "nu", "shift", "stderr", "n_seeds"])
        for r in by_nu:
            w.writerow([fmt(x) for x in r])
    # every finished run's states, so that the table outlives the run directories
    runs_path = os.path.join(os.path.dirname(os.path.abspath(args.csv)), "runs.csv")
    with open(runs_path, "w", newline="") as f:
        w = csv.writer(f)
        cols = ["K", "p", "C_star", "nu_star", "rattler_fraction", "nu_c", "K_linear", "K_perturbation"]
        w.writerow(["system", "setting", "value", "seed", "nu"] + cols + ["cpu_s"])
        for system in args.systems:
            variants = [(None, None)] + [(st, v) for st, _, _, v in settings_for(system)]
            for setting, value in variants:
                for seed in args.seeds:
                    got = read_run(run_dir(args.out, system, setting, value, seed))
                    if not got:
                        continue
                    rows, cpu = got
                    for nu in sorted(rows):
                        w.writerow([system, setting or "reference", "" if value is None else value, seed, nu] +
                                   [fmt(number(rows[nu], c)) for c in cols] + [fmt(cpu)])
    print("%-5s %-16s %-8s %-16s %10s %9s %3s %8s %7s" % tuple(["system", "setting", "value", "quantity", "shift",
                                                                "stderr", "n", "cpu_s", "speedup"]))
    for r in out_rows:
        sig = abs(r[4]) / r[5] if r[5] == r[5] and r[5] > 0 else float("nan")
        print("%-5s %-16s %-8s %-16s %+10.4f %9.4f %3d %8.1f %7.2f%s" % (r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7],
                                                                      r[8], "  *" if sig > 2 else ""))
    print("(* |shift| > 2 stderr)  written: %s, %s, %s" % (args.csv, by_nu_path, runs_path))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="runs/accuracy_study")
    ap.add_argument("--systems", default="mono,mix")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 1 ... N")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--bin", default="build/release/granmix")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--csv", default="docs/data/accuracy/trade.csv")
    args = ap.parse_args()
    args.systems = [s for s in args.systems.split(",") if s]
    for s in args.systems:
        if s not in SYSTEMS:
            sys.exit("accuracy_study: unknown system %r (known: %s)" % (s, ", ".join(SYSTEMS)))
    args.seeds = list(range(1, args.seeds + 1))
    BIN[0] = args.bin
    failures = 0
    if not args.report_only:
        failures = run_all(args)
    report(args)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
