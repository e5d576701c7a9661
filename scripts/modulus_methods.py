#!/usr/bin/env python3
"""Linear-response K against the paper's perturbation K on relaxed snapshots: value, wall time
of each method, and what the Newton polish (protocol.accept_polished) changes.

  /usr/bin/python3 scripts/modulus_methods.py --bin build/release/granmix \
      --csv docs/data/equilibrium/modulus_methods.csv runs/paper/runs/nb*_seed1/state_nu0.{69,75,82}00.h5

Per snapshot it runs `granmix modulus SNAP --method both` (both methods by the run's own code,
the default [protocol] settings: dnu = 1.5e-4, FIRE to 1e-6) and `granmix certify SNAP`
--polish (KINSOL certificate; its K is then the linear-response K of the Newton-polished state,
written to a scratch file). Only reads the snapshots."""
import argparse, csv, json, os, re, subprocess, sys, tempfile


def last_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()
    return json.loads(out[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/release/granmix")
    ap.add_argument("--csv", required=True)
    ap.add_argument("snapshots", nargs="+")
    a = ap.parse_args()
    rows = []
    for snap in a.snapshots:
        m = re.search(r"nb(\d+)_seed(\d+)/state_nu([0-9.]+)\.h5$", snap)
        mod = last_json([a.bin, "modulus", snap, "--method", "both"])
        with tempfile.TemporaryDirectory() as tmp:  # the polished state goes to a scratch file
            cert = last_json([a.bin, "certify", snap, "--polish", os.path.join(tmp, "polished.h5")])
        r = {
            "N_B_total": m.group(1) if m else "", "seed": m.group(2) if m else "", "nu": m.group(3) if m else "",
            "particles": mod["particles"],
            "K_linear": mod.get("K_linear"), "K_perturbation": mod.get("K_perturbation"),
            "rel_diff": mod.get("K_rel_difference"),
            "t_linear_s": mod.get("K_linear_seconds"), "t_perturbation_s": mod.get("K_perturbation_seconds"),
            "perturb_steps": mod.get("relax_perturb_steps"), "perturb_converged": mod.get("relax_perturb_converged"),
            "K_contacts_changed": mod.get("K_contacts_changed"),
            "eq_passes": cert.get("passes"), "eq_residual_before": cert.get("residual_before"),
            "eq_correction": cert.get("correction"), "eq_seconds": cert.get("certificate_seconds"),
            "contacts_opened": cert.get("contacts_opened"), "contacts_closed": cert.get("contacts_closed"),
            "K_linear_polished": cert.get("K"),
        }
        if r["K_linear"] and r["K_linear_polished"]:
            r["rel_polish"] = (r["K_linear_polished"] - r["K_linear"]) / r["K_linear"]
        rows.append(r)
        print(json.dumps(r), flush=True)
    os.makedirs(os.path.dirname(a.csv) or ".", exist_ok=True)
    keys = list(rows[0].keys()) + (["rel_polish"] if "rel_polish" not in rows[0] else [])
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)


if __name__ == "__main__":
    sys.exit(main())
