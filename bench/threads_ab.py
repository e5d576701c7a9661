#!/usr/bin/env python3
"""Threads against one thread in the same binary, interleaved (1, 2, 1, 2, ... threads).

Runs a Google Benchmark binary (bench_engine or bench_scaling) with OMP_NUM_THREADS=1 and =T in
alternating rounds on the same filter and prints, per benchmark, the median wall-clock ns per
particle-step at each count and the speed-up t(1)/t(T) with its range over the rounds. Wall time
(not CPU time: T threads spend T times the CPU seconds), interleaving and medians keep a shared,
noisy machine from deciding the answer.

  /usr/bin/python3 bench/threads_ab.py build/release/bench/bench_scaling --threads 2 --rounds 5 \
      --filter '^scaling/NB=22500/tiles=2$'
"""
import argparse
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ab_engine  # noqa: E402  (the runner of one benchmark binary)


def run(exe, flt, min_time, threads):
    return ab_engine.run(exe, flt, min_time, env=dict(os.environ, OMP_NUM_THREADS=str(threads)),
                         counter="ns_per_particle")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("exe")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--filter", required=True)
    ap.add_argument("--min-time", default="1")
    o = ap.parse_args()
    one, many = {}, {}
    for r in range(o.rounds):
        for t, acc in ((1, one), (o.threads, many)):
            for k, v in run(o.exe, o.filter, o.min_time, t).items():
                acc.setdefault(k, []).append(v)
        print(f"round {r + 1}/{o.rounds} done", file=sys.stderr, flush=True)
    print(f"{'benchmark':50s} {'1 thr ns':>9s} {str(o.threads) + ' thr ns':>9s} {'speed-up':>8s} {'range':>13s}")
    for k in one:
        if k not in many:
            continue
        sp = sorted(a / b for a, b in zip(one[k], many[k]))
        print(f"{k:50s} {statistics.median(one[k]):9.2f} {statistics.median(many[k]):9.2f} "
              f"{statistics.median(sp):8.3f} {sp[0]:6.3f}-{sp[-1]:.3f}")


if __name__ == "__main__":
    main()
