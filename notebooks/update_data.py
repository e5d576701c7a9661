#!/usr/bin/python3
"""Refreshes the small sweep shipped in notebooks/data/ from a (possibly still running) sweep.

usage: /usr/bin/python3 notebooks/update_data.py [SWEEP_DIR=runs/paper] [--snapshot-nb N ...]

Copies, keeping the layout of a sweep directory (so the notebooks read both alike):
- states.csv: the rows of every finished run (runs/*/states.csv), header order of the first;
- runs/nb*_seed*/run.json of every finished run (timings, nu_c; ~1.5 KB each);
- runs/nb{min}_seed1/pv.csv and runs/nb{max}_seed1/pv.csv (the p-V curves);
- the relaxed snapshots (and their .xdmf, when the run wrote one) at nu = 0.69 and 0.82 of the smallest and the largest N_B (seed 1), or
  of the N_B given with --snapshot-nb;
- next to each snapshot pores_A_<stem>.csv.gz: kind,radius of `granmix pores --species A`
  (for 04_pores.ipynb where no binary with `pores` is built).
Reads the sweep only; prints the size of what it wrote.
"""
import argparse
import gzip
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import granmix_nb as nb  # noqa: E402

SNAP_NUS = ("0.6900", "0.8200")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sweep", nargs="?", default=str(nb.REPO / "runs" / "paper"))
    ap.add_argument("--out", default=str(HERE / "data"))
    ap.add_argument("--snapshot-nb", type=int, nargs="*", help="N_B of the shipped snapshots")
    a = ap.parse_args()
    src, out = Path(a.sweep), Path(a.out)
    finished = [r for r in nb.run_dirs(src) if (r / "states.csv").exists()]
    if not finished:
        sys.exit(f"no finished run under {src}/runs")
    (out / "runs").mkdir(parents=True, exist_ok=True)
    nb.combine_states([r / "states.csv" for r in finished], out / "states.csv")
    for r in finished:
        d = out / "runs" / r.name
        d.mkdir(exist_ok=True)
        shutil.copy2(r / "run.json", d / "run.json")
    seed1 = [r for r in finished if r.name.endswith("_seed1")] or finished
    nbs = sorted({int(r.name[2:].split("_seed")[0]) for r in seed1})
    chosen = a.snapshot_nb or sorted({nbs[0], nbs[-1]})
    for r in seed1:
        n_b = int(r.name[2:].split("_seed")[0])
        d = out / "runs" / r.name
        if n_b in (nbs[0], nbs[-1]) and (r / "pv.csv").exists():
            shutil.copy2(r / "pv.csv", d / "pv.csv")
        if n_b not in chosen:
            for old in list(d.glob("state_nu*.h5")) + list(d.glob("state_nu*.xdmf")) + list(d.glob("pores_*.csv.gz")) + (
                    [d / "pv.csv"] if n_b not in (nbs[0], nbs[-1]) else []):
                old.unlink(missing_ok=True)
            continue
        for nu in SNAP_NUS:
            s = r / f"state_nu{nu}.h5"
            if not s.exists():
                continue
            shutil.copy2(s, d / s.name)
            if s.with_suffix(".xdmf").exists():        # ParaView description (write_xdmf)
                shutil.copy2(s.with_suffix(".xdmf"), d / s.with_suffix(".xdmf").name)
            exe = nb.granmix_exe("pores")
            if exe is None:
                print("no granmix binary with `pores`: pores CSV not refreshed", file=sys.stderr)
                continue
            with tempfile.TemporaryDirectory() as tmp:
                csvp = Path(tmp) / "p.csv"
                subprocess.run([str(exe), "pores", str(s), "--species", "A", "--out", str(csvp)],
                               check=True, capture_output=True, timeout=1200)
                t = nb.read_csv(csvp)
                with gzip.open(d / f"pores_A_{s.stem}.csv.gz", "wt", compresslevel=9) as f:
                    f.write("kind,radius\n")
                    for k, v in zip(t["kind"], t["radius"]):
                        f.write(f"{k},{v:.6g}\n")
    # runs of an older refresh that are not in the sweep any more
    keep = {r.name for r in finished}
    for d in (out / "runs").iterdir():
        if d.is_dir() and d.name not in keep:
            shutil.rmtree(d)
    total = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    print(f"{len(finished)} runs ({', '.join(r.name for r in finished)}); snapshots of N_B = {chosen}; "
          f"{total / 1e6:.2f} MB in {out}")


if __name__ == "__main__":
    main()
