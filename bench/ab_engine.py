#!/usr/bin/env python3
"""Interleaved A/B comparison of two bench_engine binaries (before/after a change).

Runs A, B, A, B, ... (--rounds each) on the same benchmark filter and prints, per benchmark,
the median CPU ns per particle-step of each and the ratio B/A with its spread over rounds.
CPU time, interleaving and medians keep a shared, noisy machine from deciding the answer.

  /usr/bin/python3 bench/ab_engine.py OLD/bench_engine NEW/bench_engine --rounds 5 \
      --filter '^(step|compress)/NB=(50|1500|22500)/hgrid/skin=0.4'
"""
import argparse
import json
import statistics
import subprocess
import sys


def run(exe, flt, min_time, env=None, counter="cpu_ns_per_particle"):
    """{benchmark name: its counter `counter`_step (or `counter` for per-particle benchmarks)}."""
    out = subprocess.run([exe, f"--benchmark_filter={flt}", "--benchmark_format=json",
                          f"--benchmark_min_time={min_time}"], capture_output=True, text=True, check=True,
                         env=env).stdout
    res = {}
    for b in json.loads(out)["benchmarks"]:
        key = counter + "_step" if counter + "_step" in b else counter
        res[b["name"]] = b[key]
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--filter", default="^(step|compress)/NB=(50|1500|22500)/hgrid/skin=0.4")
    ap.add_argument("--min-time", default="0.5")
    o = ap.parse_args()
    A, B = {}, {}
    for r in range(o.rounds):
        for exe, acc in ((o.a, A), (o.b, B)):
            for k, v in run(exe, o.filter, o.min_time).items():
                acc.setdefault(k, []).append(v)
        print(f"round {r + 1}/{o.rounds} done", file=sys.stderr, flush=True)
    print(f"{'benchmark':58s} {'A ns':>8s} {'B ns':>8s} {'B/A':>7s} {'range of B/A':>15s}")
    for k in A:
        if k not in B:
            continue
        ratios = sorted(b / a for a, b in zip(A[k], B[k]))
        print(f"{k:58s} {statistics.median(A[k]):8.2f} {statistics.median(B[k]):8.2f} "
              f"{statistics.median(ratios):7.3f} {ratios[0]:7.3f}-{ratios[-1]:.3f}")


if __name__ == "__main__":
    main()
