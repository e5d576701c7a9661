"""The machinery the study scripts share (accuracy_study.py, jamming_study.py): a resumable queue
of `granmix run`s on one frozen copy of the binary, a progress log, and reading a finished run.

A task is (what, run_dir, config_text): the configuration goes to run_dir + ".toml", the run's
output to run_dir + ".log". A run whose run.json exists is done and skipped; an interrupted run
resumes from its checkpoint (granmix run on the same --out). Each run uses one thread, `jobs`
run at a time, in the order given.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time


class Progress:
    """Timestamped lines to OUT/study.log and stderr; runs done of the total, rate and ETA."""

    def __init__(self, out, total):
        self.log = open(os.path.join(out, "study.log"), "a")
        self.total, self.done, self.ran, self.t0 = total, 0, 0, time.time()

    def line(self, text):
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        self.log.write("%s %s\n" % (stamp, text))
        self.log.flush()
        print("%s %s" % (stamp, text), file=sys.stderr, flush=True)

    def finished(self, what, ran):
        self.done += 1
        self.ran += ran
        el = time.time() - self.t0
        rate = self.ran / el if el > 0 else 0  # of the runs this session made
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        self.line("%d/%d %s %s; %.2f runs/min, ETA %s" % (self.done, self.total, what, "done" if ran else "(had run)",
                                                      rate * 60, "%.0f min" % (eta / 60) if eta == eta else "?"))


def frozen_binary(out, source):
    """OUT/granmix, copied from `source` the first time: every run of a study by one binary, so
    that rebuilding the tree meanwhile changes nothing (delete it to change the binary)."""
    exe = os.path.join(out, "granmix")
    if not os.path.exists(exe):
        if not os.access(source, os.X_OK):
            sys.exit("no granmix binary at %s (build it, or give --bin)" % source)
        shutil.copy2(source, exe)
    return exe


def run_tasks(out, source_bin, tasks, jobs, title):
    """Runs the tasks; returns the number that failed."""
    os.makedirs(out, exist_ok=True)
    exe = frozen_binary(out, source_bin)
    todo = list(tasks)
    prog = Progress(out, len(todo))
    version = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.strip()
    prog.line("binary %s: %s" % (exe, version))
    prog.line("%s: %d runs with %d jobs" % (title, len(todo), jobs))
    running, failures = [], 0
    while todo or running:
        while todo and len(running) < jobs:
            what, d, cfg_text = todo.pop(0)
            if os.path.exists(os.path.join(d, "run.json")):
                prog.finished(what, False)
                continue
            os.makedirs(os.path.dirname(d), exist_ok=True)
            with open(d + ".toml", "w") as f:
                f.write(cfg_text)
            log = open(d + ".log", "a")
            p = subprocess.Popen([exe, "run", d + ".toml", "--out", d, "--quiet", "--threads", "1"], stdout=log,
                                 stderr=subprocess.STDOUT)
            running.append((p, what, log))
        time.sleep(0.5)
        for item in list(running):
            p, what, log = item
            if p.poll() is None:
                continue
            running.remove(item)
            log.close()
            if p.returncode != 0:
                failures += 1
                prog.line("FAILED %s (exit %d; see its .log)" % (what, p.returncode))
            else:
                prog.finished(what, True)
    return failures


def read_run(d):
    """({round(nu, 4): states.csv row}, the run's CPU seconds), or None when not finished."""
    rj = os.path.join(d, "run.json")
    if not os.path.exists(rj):
        return None
    with open(rj) as f:
        info = json.load(f)
    rows = {}
    with open(os.path.join(d, "states.csv"), newline="") as f:
        for r in csv.DictReader(f):
            rows[round(float(r["nu"]), 4)] = r
    return rows, float(info.get("cpu_s") or "nan")


def mean_se(xs):
    """Mean, standard error and count of the finite values."""
    xs = [x for x in xs if x == x]
    n = len(xs)
    if n == 0:
        return float("nan"), float("nan"), 0
    m = sum(xs) / n
    if n < 2:
        return m, float("nan"), n
    return m, math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1) / n), n


def median(xs):
    xs = sorted(x for x in xs if x == x)
    if not xs:
        return float("nan")
    k = len(xs) // 2
    return xs[k] if len(xs) % 2 else 0.5 * (xs[k - 1] + xs[k])
