#!/usr/bin/env python3
"""The elastic tensor of a run's relaxed states by both methods (`granmix elastic --method
both`, the run's own config.toml), beside the columns the run itself recorded (states.csv:
K_linear, G, elastic_seconds, K_linear_seconds), as one CSV row per state.

  /usr/bin/python3 scripts/elastic_table.py --bin build/release/granmix --run RUN_DIR \
      --csv docs/data/elastic/elastic_states.csv [--strains 0,2e-6 --polish-tol 1e-9]

Each state is measured at every strain of --strains (0: the default protocol.dnu / nu) with the
run's relaxation; with --polish-tol T also on the state relaxed further by FIRE to T and
Newton-polished (`granmix certify --fire T --polish`, a scratch file), its perturbations
relaxed to protocol.relax_force_tol = T (column polished = 1).

Columns: nu, p_n; K, G, G_pure_shear (linear response) and K_pert, G_pure_shear_pert
(perturbation) in the law's reduced unit with r_A (as states.csv's K); their relative
differences; C_normal_rel (max |C_normal,pert - C_normal,lin| / max |C_normal,lin|); anisotropy,
zener; C11, C12, C44 means over the cubic-equivalent entries (reduced); the wall seconds of the
linear tensor and of the seven relaxed perturbations; and from states.csv K_linear (the run's
linear K), G_run, elastic_seconds_run, K_linear_seconds_run. Only reads the run directory."""
import argparse, csv, glob, json, os, re, shutil, subprocess, sys, tempfile


def last_json(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    lines = r.stdout.strip().splitlines()
    if not lines:
        raise RuntimeError(" ".join(cmd) + ": no output: " + r.stderr.strip())
    return json.loads(lines[-1])


def measure(e, tag, st):
    """One row from the JSON of `granmix elastic --method both` and the state's states.csv row."""
    red = e["K_reduced"] / e["K"]  # the law's reduction with r_A (Pa -> reduced)
    C = e["C"]
    p = e["perturbation"]
    row = {
        "strain": p["strain"], "p_n": e["p_n"], "particles": e["particles"], "non_rattlers": e["linear"]["particles"],
        "K": e["K_reduced"], "K_pert": red * p["K_volumetric"], "K_rel": e["K_perturbation_rel_difference"],
        "G": e["G_reduced"], "G_pure_shear": red * e["G_pure_shear"], "G_pure_shear_pert": red * p["G_pure_shear"],
        "G_pure_shear_rel": e["G_pure_shear_perturbation_rel_difference"],
        "C_normal_rel": e["C_normal_max_rel_difference"],
        "G_over_K": e["G"] / e["K"], "anisotropy": e["anisotropy"], "zener": e["zener"],
        "C11": red * (C[0][0] + C[1][1] + C[2][2]) / 3,
        "C12": red * (C[0][1] + C[0][2] + C[1][2] + C[1][0] + C[2][0] + C[2][1]) / 6,
        "C44": red * (C[3][3] + C[4][4] + C[5][5]) / 3,
        "t_linear_s": e["linear"]["seconds"], "t_perturbation_s": p["seconds"],
        "pert_ok": int(p["ok"]),
        "K_linear_run": st.get("K_linear", ""), "G_run": st.get("G", ""),
        "elastic_seconds_run": st.get("elastic_seconds", ""), "K_linear_seconds_run": st.get("K_linear_seconds", ""),
    }
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/release/granmix")
    ap.add_argument("--run", required=True, help="a finished run directory (states.csv, state_nu*.h5, config.toml)")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--strains", default="0", help="comma-separated strains of the perturbation (0: protocol.dnu / nu)")
    ap.add_argument("--polish-tol", type=float, default=0.0, help="also on the state relaxed to this and polished")
    a = ap.parse_args()
    strains = [float(x) for x in a.strains.split(",")]
    tmp = tempfile.mkdtemp(prefix="elastic_table_")
    run_cfg = os.path.join(a.run, "config.toml")
    tight_cfg = os.path.join(tmp, "tight.toml")
    if a.polish_tol > 0:
        text = open(run_cfg).read()
        text, n = re.subn(r"(?m)^relax_force_tol\s*=.*$", "relax_force_tol = %g" % a.polish_tol, text)
        if n != 1:
            raise SystemExit(run_cfg + ": no protocol.relax_force_tol line to tighten")
        open(tight_cfg, "w").write(text)
    states = {}
    with open(os.path.join(a.run, "states.csv"), newline="") as f:
        for r in csv.DictReader(f):
            states["%.4f" % float(r["nu_nominal"])] = r
    rows = []
    for snap in sorted(glob.glob(os.path.join(a.run, "state_nu*.h5"))):
        tag = re.search(r"state_nu([0-9.]+)\.h5$", snap).group(1)
        variants = [(snap, run_cfg, 0)]
        if a.polish_tol > 0:
            pol = os.path.join(tmp, "polished_" + tag + ".h5")
            last_json([a.bin, "certify", snap, "--fire", "%g" % a.polish_tol, "--polish", pol])
            variants.append((pol, tight_cfg, 1))
        for path, cfg, polished in variants:
            for strain in strains:
                cmd = [a.bin, "elastic", path, "--method", "both", "--config", cfg]
                if strain > 0:
                    cmd += ["--strain", "%g" % strain]
                row = measure(last_json(cmd), tag, states.get("%.4f" % float(tag), {}))
                row = {"nu": tag, "polished": polished, "strain": row.pop("strain"), **row}
                rows.append(row)
                print(json.dumps(row), flush=True)
    shutil.rmtree(tmp)
    if not rows:
        raise SystemExit(a.run + ": no state_nu*.h5")
    os.makedirs(os.path.dirname(a.csv) or ".", exist_ok=True)
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    sys.exit(main())
