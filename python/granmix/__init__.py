"""granmix from Python: the library the `granmix` CLI is built on (docs/python.md).

Snapshots are dicts of numpy arrays (position (N, 3) m, radius (N) m, species (N) int32,
velocity (N, 3) or (0, 3), box (3) m, material, time, step, stage, attributes). Functions that
take a snapshot accept such a dict or the path of an HDF5 snapshot. Results are dicts; tables
(contacts, pores, states.csv, pv.csv) are pandas DataFrames when pandas is installed (else dicts
of numpy columns; set ``granmix.TABLES = "numpy"`` to always get those).

A configuration is a path (str or os.PathLike) of a TOML file, a TOML text (a str with a
newline, '=' or '['), or None / "" (the defaults of docs/user-guide.md).

Errors raised by the library keep its message: ValueError for bad input (a bad key, value or
snapshot field), RuntimeError otherwise (e.g. an unreadable file, naming it).

``granmix.theory`` holds the paper's predictions (include/granmix/theory.hpp), vectorised
over numpy arrays.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from . import _granmix
from ._granmix import HAVE_PORES, HAVE_SUNDIALS, __version__, detector_names, theory

try:
    import pandas as _pd
except ImportError:  # pandas is optional: tables are then dicts of numpy arrays
    _pd = None

TABLES = "pandas" if _pd is not None else "numpy"

__all__ = ["read_snapshot", "write_snapshot", "read_lammps_data", "analyze", "contacts", "pores",
           "certify", "modulus", "elastic", "run", "read_run", "read_table", "config_toml", "contact_duration",
           "theory", "detector_names", "HAVE_PORES", "HAVE_SUNDIALS", "TABLES", "__version__"]


# ---------------------------------------------------------------- helpers
def _table(columns: dict):
    """A table from {name: 1-D array}: a DataFrame when pandas is present and TABLES says so."""
    if TABLES == "pandas" and _pd is not None:
        return _pd.DataFrame(columns)
    return columns


def _snapshot_arg(snapshot):
    if isinstance(snapshot, dict):
        return snapshot
    return os.fspath(snapshot)


def _config_arg(config):
    """(text or path, is_path) of a configuration argument (see the module's doc)."""
    if config is None:
        return "", False
    if isinstance(config, os.PathLike):
        return os.fspath(config), True
    if not isinstance(config, str):
        raise TypeError(f"config: a path or a TOML string, not {type(config).__name__}")
    if config.strip() == "" or "\n" in config or "=" in config or config.lstrip().startswith("["):
        return config, False
    return config, True


def _columns(rows):
    """Row dicts (union of keys, first-seen order) as numpy columns: float where every value is
    a number or empty, else object."""
    keys = []
    seen = set()
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                keys.append(k)
    cols = {}
    for k in keys:
        vals = [r.get(k, math.nan) for r in rows]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            cols[k] = np.array(vals, dtype=float)
        else:
            cols[k] = np.array(["" if (isinstance(v, float) and math.isnan(v)) else v for v in vals], dtype=object)
    return cols


# ---------------------------------------------------------------- snapshots
def read_snapshot(path) -> dict:
    """An HDF5 snapshot (docs/format.md, either format version) as a dict of numpy arrays.
    `attributes` holds the state's numeric attributes besides time and step (e.g. the
    certificate's eq_*)."""
    return _granmix.read_snapshot(os.fspath(path))


def write_snapshot(path, snapshot: dict | None = None, **fields) -> None:
    """Writes a snapshot atomically: a dict as read_snapshot returns (or its fields as keyword
    arguments: position, radius, box required; species default 0). Validated first: a bad
    field raises ValueError naming it and writes nothing."""
    d = dict(snapshot or {})
    d.update(fields)
    _granmix.write_snapshot(os.fspath(path), d)


def read_lammps_data(path) -> dict:
    """A LAMMPS data file (atom_style sphere) as a snapshot dict."""
    return _granmix.read_lammps_data(os.fspath(path))


# ---------------------------------------------------------------- analyses
_TENSORS = ("fabric", "fabric_T", "sigma")
_PER_PARTICLE = {"contacts_per_particle": np.uint32, "stable_contacts": np.uint32, "non_rattler": bool}


def analyze(snapshot, detector: str = "hgrid", min_contacts: int = 4, stiffness: float = 0.0,
            per_particle: bool = False) -> dict:
    """Static analysis of a packing (`granmix analyze`; docs/analysis.md): counts, C*, nu*,
    moments, fabric, stress and the pressure decomposition. Tensors are 3x3 arrays; with
    per_particle, contacts_per_particle, stable_contacts and non_rattler are arrays."""
    a = _granmix.analyze(_snapshot_arg(snapshot), detector, min_contacts, stiffness, per_particle)
    for k in _TENSORS:
        if k in a:
            a[k] = np.array(a[k], dtype=float)
    if "P_type" in a:
        a["P_type"] = np.array(a["P_type"], dtype=float)
    for k, t in _PER_PARTICLE.items():
        if k in a:
            a[k] = np.array(a[k], dtype=t)
    return a


def contacts(snapshot, detector: str = "hgrid"):
    """Every overlapping pair (`granmix contacts`): columns i < j (indices into the snapshot's
    arrays) and overlap (m)."""
    return _table(_granmix.contacts(_snapshot_arg(snapshot), detector))


def _xyz(d, key):
    a = d.pop(key)
    for k, c in zip("xyz", a.T if a.size else np.zeros((3, 0))):
        d[f"{key}_{k}" if key != "centre" else k] = np.ascontiguousarray(c)


def pores(snapshot, species: str = "all", merge: bool = True, shell: float = 0.0,
          flat_tolerance: float = 1e-4, bins: int = 20) -> dict:
    """Pore bodies and throats of the regular triangulation (`granmix pores`; docs/pores.md).
    The summary keys are the command's; `body_table` (radius, x, y, z, void_volume,
    cell_volume, cells, open) and `throat_table` (radius, x, y, z, normal_x/y/z, body0, body1,
    facets, open) are tables (m, m^3)."""
    if not HAVE_PORES:
        raise RuntimeError("granmix was built without the pore analyser (GRANMIX_WITH_PORES=OFF)")
    p = _granmix.pores(_snapshot_arg(snapshot), species, merge, shell, flat_tolerance, bins)
    for key in ("body_table", "throat_table"):
        t = dict(p[key])
        _xyz(t, "centre")
        if "normal" in t:
            _xyz(t, "normal")
        t["open"] = t["open"].astype(bool)
        order = ["radius", "x", "y", "z"] + [k for k in t if k not in ("radius", "x", "y", "z")]
        p[key] = _table({k: t[k] for k in order})
    return p


def certify(snapshot, residual_tol: float = 1e-6, correction_tol: float = 1e-3, kinetic_tol: float = 1e-6,
            ftol: float = 1e-11, max_step: float = 1.0, linear_solver: str = "auto", detector: str = "hgrid",
            fire: float = 0.0, modulus: bool = True, modulus_solver: str = "auto",
            rattler_loads: bool = True, polish: bool = False) -> dict:
    """Equilibrium certificate (KINSOL) and linear-response bulk modulus (`granmix certify`;
    docs/equilibrium.md). The keys are the command's. With polish (the command's --polish),
    `polished_position` holds the Newton-polished positions ((0, 3) when the solve did not
    converge) and K is that of the polished state; without, K is that of the input, as the
    command computes it. With fire > 0 the state is first relaxed by FIRE to that
    max|F_i|/<|f_c|>."""
    if not HAVE_SUNDIALS:
        raise RuntimeError("granmix was built without SUNDIALS (GRANMIX_WITH_SUNDIALS=OFF): no certificate")
    return _granmix.certify(_snapshot_arg(snapshot), residual_tol, correction_tol, kinetic_tol, ftol, max_step,
                            linear_solver, detector, fire, modulus, modulus_solver, rattler_loads, polish)


def modulus(snapshot, config=None, method: str = "both") -> dict:
    """Bulk modulus of a relaxed state by the run's code (`granmix modulus`): "linear"
    (linear response of the contact network), "perturbation" (the paper's volumetric step
    protocol.dnu, relaxed again) or "both" (with K_rel_difference). The configuration's
    [protocol] gives dnu, the relaxation and the detector."""
    text, is_path = _config_arg(config)
    return _granmix.modulus(_snapshot_arg(snapshot), text, is_path, method)


def elastic(snapshot, config=None, method: str = "linear", strain: float = 0.0, solver: str = "auto") -> dict:
    """The 6x6 elastic tensor of a relaxed state (`granmix elastic`): "linear" (linear response
    of the contact network: C, a 6x6 numpy array in Pa, Voigt order xx yy zz yz xz xy with
    engineering shear strains; K, G, anisotropy), "perturbation" (strain steps of the box
    relaxed again: the normal block, K, the pure-shear G) or "both" (with their differences);
    `strain` 0 = protocol.dnu / nu. Raises RuntimeError when a method failed."""
    text, is_path = _config_arg(config)
    out = _granmix.elastic(_snapshot_arg(snapshot), text, is_path, method, float(strain), solver)
    if not out["ok"]:
        raise RuntimeError("elastic: " + out["message"])
    for key in ("C",):
        if key in out:
            out[key] = np.array(out[key], dtype=float)
    return out


def contact_duration(r_i, r_j, density: float = 2000.0, stiffness: float = 5e8, viscosity: float = 1.0):
    """The linear law's contact duration t_c (s) of spheres of radii r_i, r_j (paper, section 2):
    pi / sqrt(k/m_ij - (gamma/2 m_ij)^2); arrays broadcast."""
    return _granmix.contact_duration(r_i, r_j, density, stiffness, viscosity)


# ---------------------------------------------------------------- configurations and runs
def config_toml(config=None) -> str:
    """The canonical TOML of a configuration (every key, as a run records it in config.toml);
    a bad key or value raises ValueError naming it."""
    text, is_path = _config_arg(config)
    return _granmix.config_toml(text, is_path)


def read_table(path):
    """A CSV written by granmix (states.csv, pv.csv) as a table."""
    return _table(_columns(_granmix.read_rows_csv(os.fspath(path))))


def read_run(out) -> dict:
    """The results of a run directory (`granmix run ... --out DIR`, docs/user-guide.md):
    states (states.csv), pv (pv.csv), run (run.json), config (config.toml text) and snapshots
    {nu: path of state_nu*.h5}. Missing files are left out (a run still going)."""
    d = Path(out)
    if not d.is_dir():
        raise FileNotFoundError(f"{d}: not a run directory")
    res = {"out": str(d)}
    if (d / "states.csv").exists():
        res["states"] = read_table(d / "states.csv")
    if (d / "pv.csv").exists():
        res["pv"] = read_table(d / "pv.csv")
    if (d / "run.json").exists():
        res["run"] = json.loads((d / "run.json").read_text())
    if (d / "config.toml").exists():
        res["config"] = (d / "config.toml").read_text()
    res["snapshots"] = {round(float(p.stem[len("state_nu"):]), 4): str(p) for p in sorted(d.glob("state_nu*.h5"))}
    return res


def run(config, out, progress: bool = False, certify: bool = True) -> dict:
    """The paper's protocol for one mixture (`granmix run CONFIG --out OUT`): runs (or resumes)
    it into the directory `out` and returns read_run(out). certify: the KINSOL certificate of
    every relaxed state, as the CLI does (when built with SUNDIALS)."""
    text, is_path = _config_arg(config)
    _granmix.run(text, is_path, os.fspath(out), progress, certify)
    return read_run(out)
