#!/usr/bin/env python3
"""The KINSOL equilibrium certificate of relaxed snapshots, with and without the rattler loads,
and what the protocol's "relax further" does to the states that still fail
(docs/equilibrium.md section 9).

  /usr/bin/python3 scripts/certify_states.py --bin build/cert-helper/granmix \
      --csv docs/data/equilibrium/certify_states.csv \
      runs/paper/runs/nb{50,200,400,800,1500,2500,4000}_seed1/state_nu0.{69,75,82}00.h5

Per snapshot: `granmix certify SNAP --no-modulus --no-rattler-loads` (the earlier certificate:
bonds among non-rattlers only), `granmix certify SNAP --no-modulus` (rattler contacts as fixed
loads), and, while that fails on the residual or the correction, `--fire TOL` with TOL = 1e-7,
then 1e-8 (FIRE from the snapshot to a 10x tighter tolerance than the runs' 1e-6, then the
certificate: what RunOptions::relax_further does in a run). Only reads the snapshots."""
import argparse, csv, json, re, subprocess


def last_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()
    return json.loads(out[-1])


def curable(c):
    """What the protocol relaxes further: a failure on the residual or on the correction."""
    return not c["passes"] and c["contacts"] > 0 and ("force residual" in c["reason"] or "correction" in c["reason"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/cert-helper/granmix")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--further", type=int, default=2, help="further relaxations at most (10x tighter each)")
    ap.add_argument("snapshots", nargs="+")
    a = ap.parse_args()
    rows = []
    for snap in a.snapshots:
        m = re.search(r"nb(\d+)_seed(\d+)/state_nu([0-9.]+)\.h5$", snap)
        base = [a.bin, "certify", snap, "--no-modulus"]
        old = last_json(base + ["--no-rattler-loads"])
        new = last_json(base)
        r = {
            "N_B_total": m.group(1) if m else "", "seed": m.group(2) if m else "", "nu": m.group(3) if m else "",
            "particles": new["particles"], "non_rattlers": new["non_rattlers"],
            "rattler_force": new["rattler_force"], "rattler_load": new["rattler_load"],
            "rattler_load_mean": new["rattler_load_mean"],
            "noloads_passes": int(old["passes"]), "noloads_residual": old["residual_before"],
            "noloads_correction": old["correction"], "noloads_reason": old["reason"],
            "loads_passes": int(new["passes"]), "loads_residual": new["residual_before"],
            "loads_residual_after": new["residual_after"], "loads_correction": new["correction"],
            "loads_reason": new["reason"],
        }
        attempts, c, steps, tol = 1, new, 0, 1e-6
        while curable(c) and attempts <= a.further:
            tol /= 10
            c = last_json(base + ["--fire", str(tol)])
            steps += c["fire"]["steps"]
            attempts += 1
        r.update({"attempts": attempts, "further_fire_steps": steps, "final_passes": int(c["passes"]),
                  "final_residual": c["residual_before"], "final_correction": c["correction"],
                  "final_reason": c["reason"]})
        rows.append(r)
        print(f"N_B_total={r['N_B_total']} nu={r['nu']}: no loads {r['noloads_passes']} ({old['residual_before']:.2e}, "
              f"{old['correction']:.2e}), loads {r['loads_passes']} ({new['residual_before']:.2e}, "
              f"{new['correction']:.2e}), after {attempts} attempt(s) {r['final_passes']} "
              f"({c['residual_before']:.2e}, {c['correction']:.2e})", flush=True)
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print(f"pass: no loads {sum(r['noloads_passes'] for r in rows)}/{len(rows)}, "
          f"loads {sum(r['loads_passes'] for r in rows)}/{len(rows)}, "
          f"loads + relax further {sum(r['final_passes'] for r in rows)}/{len(rows)}")


if __name__ == "__main__":
    main()
