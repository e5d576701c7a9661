#!/usr/bin/env python3
"""Cost of friction per particle-step, and the frictionless path against another build.

Imports the W1 packing (tests/data/packed_w1.data.gz: 1050 equal spheres at nu = 0.82, the
paper's linear material) into a snapshot, makes a copy with friction (material.friction = MU,
tangential_stiffness 2/7, no tangential dashpot) and runs `granmix step` on both, interleaved,
ROUNDS times: the median ns per particle-step of each and the ratio mu>0 / mu=0. With --base
GRANMIX (another build, e.g. the tree before friction) the mu = 0 snapshot is also stepped by it,
interleaved, and the two final states are compared bit for bit (the frictionless engine must
not change).

  /usr/bin/python3 bench/friction_cost.py build/release/granmix --base OTHER/granmix --rounds 5
"""
import argparse
import gzip
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def step(exe, snap, steps, out):
    r = subprocess.run([exe, "step", snap, "--steps", str(steps), "--out", out], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{exe} step {snap}: {r.stderr.strip()}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def state(path):
    with h5py.File(path, "r") as f:
        t = f["/particles/trajectory"]
        return t["position/value"][...], t["velocity/value"][...]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("granmix")
    ap.add_argument("--base", help="another granmix: the mu = 0 runs compared with it (time and bits)")
    ap.add_argument("--mu", type=float, default=0.1)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--rounds", type=int, default=5)
    o = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="granmix_friction_cost_")
    try:
        data = os.path.join(tmp, "w1.data")
        with gzip.open(os.path.join(HERE, "..", "tests", "data", "packed_w1.data.gz"), "rb") as src, open(data, "wb") as dst:
            shutil.copyfileobj(src, dst)
        plain, fric = os.path.join(tmp, "w1_mu0.h5"), os.path.join(tmp, "w1_mu.h5")
        subprocess.run([o.granmix, "import-lammps", data, "--law", "linear", "--stiffness", "5e8", "--viscosity", "1",
                        "--background-viscosity", "0.1", "--out", plain], check=True, capture_output=True)
        shutil.copy(plain, fric)
        with h5py.File(fric, "r+") as f:
            m = f["/granmix/material"]
            m.attrs["friction"] = o.mu
            m.attrs["tangential_stiffness"] = 2.0 / 7.0
            m.attrs["tangential_viscosity"] = 0.0
        runs = [("mu=0", o.granmix, plain), (f"mu={o.mu:g}", o.granmix, fric)]
        if o.base:
            runs.append(("mu=0 base", o.base, plain))
        ns = {k: [] for k, _, _ in runs}
        for r in range(o.rounds):
            for k, exe, snap in runs:
                out = os.path.join(tmp, k.replace(" ", "_") + ".h5")
                res = step(exe, snap, o.steps, out)
                ns[k].append(res["ns_per_particle_step"])
                print(f"round {r + 1} {k:10s} {res['ns_per_particle_step']:8.2f} ns/particle-step, "
                      f"contacts {res['contacts']}, rebuilds {res['neighbor_rebuilds']}", flush=True)
        print(f"W1, {o.steps} steps of `granmix step`, {o.rounds} interleaved rounds, median wall ns per particle-step")
        for k in ns:
            print(f"  {k:10s} {statistics.median(ns[k]):8.2f}  (rounds: {', '.join(f'{x:.2f}' for x in ns[k])})")
        ratios = sorted(b / a for a, b in zip(ns["mu=0"], ns[f"mu={o.mu:g}"]))
        print(f"  friction cost ratio mu={o.mu:g} / mu=0: median {statistics.median(ratios):.3f} "
              f"(range {ratios[0]:.3f}-{ratios[-1]:.3f})")
        if o.base:
            ratios = sorted(a / b for a, b in zip(ns["mu=0"], ns["mu=0 base"]))
            print(f"  mu=0 this build / base: median {statistics.median(ratios):.3f} "
                  f"(range {ratios[0]:.3f}-{ratios[-1]:.3f})")
            pa, va = state(os.path.join(tmp, "mu=0.h5"))
            pb, vb = state(os.path.join(tmp, "mu=0_base.h5"))
            same = np.array_equal(pa, pb) and np.array_equal(va, vb)
            print(f"  mu=0 final state identical to the base build's, bit for bit: {'yes' if same else 'NO'}")
            if not same:
                return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
