"""Shared helpers of the granmix notebooks: read a sweep, group its states, draw the paper's
figures in one style, the paper's constants and closed-form curves, and save figures.

A *sweep directory* is what `granmix sweep CONFIG --out DIR` writes: `DIR/states.csv` (one row
per state) and `DIR/runs/nb{N}_seed{S}/` (pv.csv, run.json, state_nu*.h5). The notebooks read
the one named by the environment variable GRANMIX_SWEEP (default: notebooks/data, the small
sweep shipped with the repository). Where DIR/states.csv is missing (a sweep still running),
the per-run states.csv files under DIR/runs/ are combined.

GRANMIX_SAVE_FIGURES=1 makes `save()` write each figure as docs/figures/NAME.png (dpi 90).

Only numpy, h5py and matplotlib (Debian's python3-* packages) are used.
"""
from __future__ import annotations

import csv
import glob
import gzip
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import matplotlib

if not os.environ.get("DISPLAY") and "ipykernel" not in sys.modules:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SWEEP = REPO / "notebooks" / "data"
FIGURES = REPO / "docs" / "figures"

# ---- the paper's constants (Kumar et al. 2016; docs/analysis.md for the fixes) ----
PHI = 0.05                      # V_B / V_A (Eq. phidefn)
BETA_MIN = PHI / (1 + PHI)      # 0.0476, the monodisperse reference (Eq. betadefn)
NU_C0 = 0.646                   # nu_c of the monodisperse case
NU_C1 = 0.682                   # the paper's fit parameter of Eq. nuceqn (beta <= 0.8)
NU_C2 = NU_C0 * (1 + PHI)       # Eq. nuceqn1, 0.678
P0_PAPER = 0.043                # p_0 of uniform size distributions
D_PAPER = 0.425                 # slope of <Delta_c> = D ln(nu/nu_c) (Fig. Dcalc)
LAMBDA = 0.4                    # minimum linear compacity (appendix B)
# appendix A: r_B/r_A that just fills the void of A in each lattice
LATTICE = {"triangle": 2 / math.sqrt(3) - 1,        # 0.1547
           "tetrahedron": math.sqrt(1.5) - 1,        # 0.2247
           "square": math.sqrt(2) - 1,               # 0.4142
           "cubic": math.sqrt(3) - 1}                # 0.7321
PAPER_NUS = (0.69, 0.72, 0.75, 0.78, 0.80, 0.82)


# ---------------------------------------------------------------- reading a sweep
def sweep_dir(path=None) -> Path:
    """The sweep directory: `path`, else $GRANMIX_SWEEP, else notebooks/data."""
    p = path or os.environ.get("GRANMIX_SWEEP") or DEFAULT_SWEEP
    p = Path(p).expanduser()
    if not p.is_absolute():
        cand = Path.cwd() / p
        p = cand if cand.exists() else REPO / p
    return p


def _convert(values):
    out = []
    numeric = True
    for v in values:
        if v == "" or v.lower() in ("nan", "null", "none"):
            out.append(math.nan)
            continue
        try:
            out.append(float(v))
        except ValueError:
            numeric = False
            break
    if numeric:
        return np.array(out, dtype=float)
    return np.array(values, dtype=object)


def read_csv(path) -> dict:
    """A CSV file (optionally .gz) as {column: numpy array}; numbers as float, else str."""
    path = Path(path)
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", newline="") as f:
        return _table(list(csv.reader(f)))


def _table(rows):
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    cols = {h: [] for h in header}
    for r in body:
        if not r:
            continue
        for h, v in zip(header, r + [""] * (len(header) - len(r))):
            cols[h].append(v)
    return {h: _convert(v) for h, v in cols.items()}


def run_key(run):
    """(N_B, seed) of a run directory: from its name nb{N}_seed{S}, else from its run.json."""
    run = Path(run)
    try:
        nb, seed = run.name[2:].split("_seed")
        if run.name.startswith("nb"):
            return int(nb), int(seed)
    except ValueError:
        pass
    try:
        j = read_json(run / "run.json")
        n_b = next(int(l.split("=")[1]) for l in j["config"].splitlines() if l.startswith("n_b"))
        return n_b, int(j.get("seed", 1))
    except (OSError, KeyError, StopIteration, ValueError):
        return (10**12, 0)


def run_dirs(sweep=None):
    """The run directories runs/nb*_seed*/ of a sweep, sorted by N_B then seed; a single
    run directory (`granmix run --out DIR`) is its own one run."""
    d = sweep_dir(sweep)
    found = [Path(p) for p in glob.glob(str(d / "runs" / "nb*_seed*")) if Path(p).is_dir()]
    if not found and (d / "run.json").exists():
        found = [d]
    return sorted(found, key=run_key)


def combine_states(paths, out=None):
    """Concatenates the rows of several states.csv files (header order of the first; columns
    missing in a file are left empty). Returns the text; writes it to `out` if given."""
    header, rows = None, []
    for p in paths:
        with open(p, newline="") as f:
            rd = csv.DictReader(f)
            if header is None:
                header = list(rd.fieldnames)
            rows.extend(rd)
    if header is None:
        raise FileNotFoundError("no states.csv among " + ", ".join(map(str, paths)))
    import io
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=header, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    if out:
        Path(out).write_text(buf.getvalue())
    return buf.getvalue()


class States:
    """The rows of a sweep: `S["K"]` is a numpy column, `S.select(mask)` a subset, `len(S)`.

    `S.nu_levels()` are the nominal volume fractions of the states, `S.groups(nu)` averages
    the rows of one nu over the seeds of each mixture (N_B)."""

    def __init__(self, cols: dict, source=""):
        self.cols = cols
        self.source = source

    def __len__(self):
        return len(next(iter(self.cols.values()))) if self.cols else 0

    def __contains__(self, c):
        return c in self.cols

    def __getitem__(self, c):
        if c not in self.cols:
            raise KeyError(f"column {c!r} is not in {self.source or 'the states table'}")
        return self.cols[c]

    def get(self, c, default=np.nan):
        return self.cols[c] if c in self.cols else np.full(len(self), default, dtype=float)

    def columns(self):
        return list(self.cols)

    def select(self, mask):
        mask = np.asarray(mask)
        return States({k: v[mask] for k, v in self.cols.items()}, self.source)

    def nu_of_rows(self):
        nu = self.get("nu_nominal")
        if np.all(np.isnan(nu)):
            nu = self["nu"]
        return np.round(nu.astype(float), 4)

    def nu_levels(self):
        return sorted(set(self.nu_of_rows().tolist()))

    def n_b_levels(self):
        return sorted(set(self["N_B_total"].astype(int).tolist()))

    def at_nu(self, nu):
        return self.select(np.isclose(self.nu_of_rows(), nu))

    def groups(self, nu, y, x="beta"):
        """For the states at `nu`: per mixture (N_B), mean x, mean y, std of y over seeds,
        number of seeds; sorted by x. Rows with y NaN are ignored."""
        sub = self.at_nu(nu)
        yv = np.asarray(y(sub) if callable(y) else sub.get(y), dtype=float)
        xv = np.asarray(x(sub) if callable(x) else sub.get(x), dtype=float)
        nb = sub["N_B_total"].astype(int)
        out = []
        for n in sorted(set(nb.tolist())):
            m = (nb == n) & ~np.isnan(yv) & ~np.isnan(xv)
            if m.any():
                out.append((xv[m].mean(), yv[m].mean(), yv[m].std() if m.sum() > 1 else 0.0, int(m.sum()), n))
        if not out:
            return (np.array([]),) * 4
        a = np.array(out, dtype=float)
        a = a[np.argsort(a[:, 0])]
        return a[:, 0], a[:, 1], a[:, 2], a[:, 3]

    def describe(self):
        nbs = self.n_b_levels()
        seeds = sorted(set(self.get("seed").astype(int).tolist())) if "seed" in self else []
        return (f"{len(self)} states from {self.source}: N_B = {nbs}, seeds = {seeds}, "
                f"nu = {self.nu_levels()}")


def load_states(sweep=None) -> States:
    """The states of a sweep directory (or a states.csv file)."""
    d = sweep_dir(sweep)
    if d.is_file():
        return States(read_csv(d), str(d))
    f = d / "states.csv"
    if f.exists():
        return States(read_csv(f), str(f))
    parts = [r / "states.csv" for r in run_dirs(d) if (r / "states.csv").exists()]
    if not parts:
        raise FileNotFoundError(f"{d}: neither states.csv nor runs/*/states.csv")
    text = combine_states(parts)
    return States(_table(list(csv.reader(text.splitlines()))), f"{len(parts)} runs under {d}/runs")


def snapshots(sweep=None):
    """{(N_B, seed, nu): path} of the relaxed snapshots runs/nb*_seed*/state_nu*.h5."""
    out = {}
    for r in run_dirs(sweep):
        nb, seed = run_key(r)
        for p in sorted(r.glob("state_nu*.h5")):
            nu = float(p.stem[len("state_nu"):])
            out[(nb, seed, round(nu, 4))] = p
    return out


def pick_snapshot(nu, which="smallest", seed=None, sweep=None):
    """The snapshot at `nu` of the smallest or largest N_B available (or N_B = which)."""
    snaps = snapshots(sweep)
    cand = [(k, p) for k, p in snaps.items() if abs(k[2] - nu) < 1e-6 and (seed is None or k[1] == seed)]
    if not cand:
        return None
    if which == "smallest":
        return min(cand, key=lambda kp: (kp[0][0], kp[0][1]))
    if which == "largest":
        return max(cand, key=lambda kp: (kp[0][0], -kp[0][1]))
    cand = [kp for kp in cand if kp[0][0] == int(which)]
    return min(cand, key=lambda kp: kp[0][1]) if cand else None


def read_snapshot(path):
    """position (N,3), radius (N), species (N), box lengths (3) and /state attrs of a snapshot."""
    import h5py
    with h5py.File(path, "r") as f:
        attrs = {}
        if "h5md" in f:  # format version 2 (docs/format.md): frame 0 of the H5MD particle group
            g = f["particles/trajectory"]
            pos = np.asarray(g["position/value"][0], dtype=float)
            rad = np.asarray(g["radius"][...], dtype=float)
            sp = np.asarray(g["species"][...], dtype=int)
            L = np.diag(np.asarray(g["box/edges/value"][0], dtype=float)).copy()
            attrs["time"] = float(g["position/time"][0])
            attrs["step"] = int(g["position/step"][0])
            state = f["granmix/state"] if "granmix/state" in f else None
        else:  # version 1
            pos = np.asarray(f["particles/position"][...], dtype=float)
            rad = np.asarray(f["particles/radius"][...], dtype=float)
            sp = np.asarray(f["particles/species"][...], dtype=int)
            L = np.asarray(f["box"].attrs["lengths"], dtype=float)
            state = f["state"] if "state" in f else None
        if state is not None:
            for k, v in state.attrs.items():
                attrs[k] = v.decode() if isinstance(v, bytes) else (v.item() if hasattr(v, "item") else v)
    return {"position": np.mod(pos, L), "radius": rad, "species": sp, "box": L, "attrs": attrs}


def read_json(path):
    with open(path) as f:
        return json.load(f)


# ---------------------------------------------------------------- the executable
def granmix_exe(command=None):
    """Path of a granmix binary ($GRANMIX_EXE, build/release/granmix, then other build/*/),
    optionally one that has `command` (an optional command such as `pores`); None if none."""
    cands = []
    if os.environ.get("GRANMIX_EXE"):
        cands.append(Path(os.environ["GRANMIX_EXE"]))
    cands.append(REPO / "build" / "release" / "granmix")
    cands += sorted(Path(p) for p in glob.glob(str(REPO / "build" / "*" / "granmix")))
    for c in cands:
        if not (c.is_file() and os.access(c, os.X_OK)):
            continue
        if command is None:
            return c
        try:
            r = subprocess.run([str(c), command, "--help"], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            continue
        # a binary built without the command prints the general help instead
        if r.returncode == 0 and not r.stdout.startswith("granmix: DEM"):
            return c
    return None


# ---------------------------------------------------------------- the paper's curves
def size_ratio_of_beta(beta, phi=PHI):
    beta = np.asarray(beta, dtype=float)
    return phi ** (1 / 3) * ((1 - beta) / beta) ** (1 / 3)


def beta_of_n_b(n_b, n_a=1000):
    return np.asarray(n_b, dtype=float) / (n_a + np.asarray(n_b, dtype=float))


def O1T(beta, phi=PHI):
    """Eq. o1o2eqnfull1 (all particles)."""
    b = np.asarray(beta, dtype=float)
    return ((1 - b) ** (2 / 3) + phi ** (1 / 3) * b ** (2 / 3)) * ((1 - b) ** (1 / 3) + phi ** (2 / 3) * b ** (1 / 3)) / (1 + phi)


def O2T(beta, phi=PHI):
    b = np.asarray(beta, dtype=float)
    return ((1 - b) ** (1 / 3) + phi ** (2 / 3) * b ** (1 / 3)) ** 3 / (1 + phi) ** 2


def mean_r_T(beta, phi=PHI):
    """<r>^T / r_A (Eq. rmomentfull)."""
    b = np.asarray(beta, dtype=float)
    return (1 - b) + b * size_ratio_of_beta(b, phi)


def nu_c_linear(beta, nu_c1=NU_C1, nu_c0=NU_C0, beta_min=BETA_MIN):
    """Eq. nuceqn."""
    return nu_c0 + (nu_c1 - nu_c0) * (np.asarray(beta, dtype=float) - beta_min) / (1 - beta_min)


def fit_nu_c1(beta, nu_c, nu_c0=NU_C0, beta_min=BETA_MIN, beta_max=0.8):
    """Least squares for the one parameter nu_c1 of Eq. nuceqn with nu_c0 fixed, beta <= 0.8."""
    b = np.asarray(beta, dtype=float)
    y = np.asarray(nu_c, dtype=float)
    m = (b <= beta_max) & ~np.isnan(y)
    s = (b[m] - beta_min) / (1 - beta_min)
    if not m.any() or np.dot(s, s) == 0:
        return math.nan
    return nu_c0 + np.dot(s, y[m] - nu_c0) / np.dot(s, s)


def omega(r, mean_r):
    """Eq. omegaapp."""
    return 2 * np.pi * (1 - np.sqrt(1 - (mean_r / (r + mean_r)) ** 2))


def bidisperse_g(beta, chi=1.0, kind="g3", phi=PHI, r_a=1.0):
    """g_3 (Eq. g_3defnbi2) or g_s (Eq. g_sdefnbi2) of the whole mixture (f_B = beta,
    r_B from Eq. radiusratio): the dashed 'T' lines (rattlers included)."""
    b = np.asarray(beta, dtype=float)
    rb = r_a * size_ratio_of_beta(b, phi)
    fa, fb = 1 - b, b
    mr = fa * r_a + fb * rb
    r3 = fa * r_a ** 3 + fb * rb ** 3
    wa, wb = fa / omega(r_a, mr), chi * fb / omega(rb, mr)
    if kind == "g3":
        return (r_a ** 3 * wa + rb ** 3 * wb) / (wa + wb) / r3
    if kind == "gs":
        return mr * (r_a ** 2 * wa + rb ** 2 * wb) / (wa + wb) / r3
    raise ValueError(kind)


def collision_time(r_b_over_r_a, r_a=1.5e-3, density=2000.0, k=5e8, gamma=1.0):
    """t_c of a BB contact (section 2): pi / sqrt(k/m_BB - (gamma/2 m_BB)^2), m_BB = m_B/2."""
    rb = r_a * np.asarray(r_b_over_r_a, dtype=float)
    m = density * 4 / 3 * np.pi * rb ** 3 / 2
    return np.pi / np.sqrt(k / m - (gamma / (2 * m)) ** 2)


def fit_through_origin(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = ~np.isnan(x) & ~np.isnan(y)
    return float(np.dot(x[m], y[m]) / np.dot(x[m], x[m])) if m.any() else math.nan


# ---------------------------------------------------------------- drawing
plt.rcParams.update({"figure.dpi": 90, "savefig.dpi": 90, "font.size": 10, "axes.grid": True,
                     "grid.alpha": 0.3, "legend.fontsize": 8, "legend.frameon": False})


def nu_color(nu, lo=0.69, hi=0.82):
    t = 0.0 if hi == lo else (nu - lo) / (hi - lo)
    return plt.get_cmap("viridis")(0.05 + 0.85 * min(max(t, 0.0), 1.0))


def plot_vs(ax, S, y, x="beta", open_symbols=False, label=True, marker="o", ms=5, lw=1.2,
            ls="-", suffix="", nus=None, **kw):
    """One line per nominal nu: y (column name or function of a States) against x (default
    beta), averaged over seeds with error bars (std) when a sweep has several."""
    for nu in (nus or S.nu_levels()):
        xs, ys, es, ns = S.groups(nu, y, x)
        if len(xs) == 0:
            continue
        c = nu_color(nu)
        mfc = "none" if open_symbols else c
        lab = (f"$\\nu$={nu:.2f}{suffix}" if label else None)
        if np.any(ns > 1):
            ax.errorbar(xs, ys, yerr=es, color=c, marker=marker, ms=ms, mfc=mfc, lw=lw, ls=ls,
                        capsize=2, label=lab, **kw)
        else:
            ax.plot(xs, ys, color=c, marker=marker, ms=ms, mfc=mfc, lw=lw, ls=ls, label=lab, **kw)


def beta_axis(ax, S=None, ylabel=None, log=False):
    ax.set_xlabel(r"$\beta = N_B^T/(N_A^T+N_B^T)$")
    if ylabel:
        ax.set_ylabel(ylabel)
    if log:
        ax.set_xscale("log")


def parity(ax, S, y, x, label=True, lo=None, hi=None, **kw):
    """y against x for every state, coloured by nu, with the slope-1 line."""
    allx, ally = [], []
    for nu in S.nu_levels():
        sub = S.at_nu(nu)
        xv = np.asarray(x(sub) if callable(x) else sub.get(x), float)
        yv = np.asarray(y(sub) if callable(y) else sub.get(y), float)
        ax.plot(xv, yv, "o", color=nu_color(nu), ms=5, label=(f"$\\nu$={nu:.2f}" if label else None), **kw)
        allx.append(xv)
        ally.append(yv)
    a = np.concatenate(allx + ally)
    a = a[~np.isnan(a)]
    if a.size:
        lo = np.min(a) if lo is None else lo
        hi = np.max(a) if hi is None else hi
        pad = 0.05 * (hi - lo if hi > lo else 1.0)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k--", lw=1, label="slope 1")


def rel_err(pred, meas):
    pred, meas = np.asarray(pred, float), np.asarray(meas, float)
    m = ~np.isnan(pred) & ~np.isnan(meas) & (meas != 0)
    return (pred[m] - meas[m]) / meas[m]


def save(fig, name):
    """Writes docs/figures/NAME.png when GRANMIX_SAVE_FIGURES=1; returns the path or None."""
    if os.environ.get("GRANMIX_SAVE_FIGURES", "0") not in ("1", "true", "yes"):
        return None
    FIGURES.mkdir(parents=True, exist_ok=True)
    p = FIGURES / f"{name}.png"
    fig.savefig(p, dpi=90, bbox_inches="tight")
    return p


def note(text):
    """A line 'ours: ...' printed under a figure (the paper's claim is in the markdown)."""
    print("ours: " + text)


def fmt(x, n=3):
    return "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{n}g}"


# ---------------------------------------------------------------- the snapshot renderer
def renderer():
    """scripts/render_snapshot.py as a module (render(), rattler_mask(), contacts())."""
    import importlib.util
    p = REPO / "scripts" / "render_snapshot.py"
    spec = importlib.util.spec_from_file_location("render_snapshot", p)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# ---------------------------------------------------------------- pores
def pores_of(snap, species="A", cache=None):
    """Body and throat radii (m) of a snapshot: by `granmix pores SNAP --species A` when a
    binary with the command exists, else from a shipped CSV next to the snapshot
    (pores_<species>_<snapshot stem>.csv[.gz]). Returns (bodies, throats, source)."""
    snap = Path(snap)
    exe = granmix_exe("pores")
    if exe is not None:
        out = Path(cache or tempfile.mkdtemp(prefix="granmix_pores_")) / f"pores_{species}_{snap.stem}.csv"
        r = subprocess.run([str(exe), "pores", str(snap), "--species", species, "--out", str(out)],
                           capture_output=True, text=True, timeout=600)
        if r.returncode == 0 and out.exists():
            t = read_csv(out)
            return _split_pores(t) + (f"{exe.relative_to(REPO) if exe.is_relative_to(REPO) else exe} pores",)
        print("granmix pores failed:", r.stderr.strip()[:300])
    for ext in (".csv", ".csv.gz"):
        f = snap.parent / f"pores_{species}_{snap.stem}{ext}"
        if f.exists():
            return _split_pores(read_csv(f)) + (str(f.relative_to(REPO) if f.is_relative_to(REPO) else f),)
    return None, None, "no granmix binary with `pores` and no shipped pores CSV for " + str(snap)


def _split_pores(t):
    kind = np.asarray(t["kind"], dtype=object)
    r = np.asarray(t["radius"], dtype=float)
    return r[kind == "body"], r[kind == "throat"]
