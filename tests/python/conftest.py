"""Shared fixtures of the tests of the Python module granmix (tests/python, ctest `python`).

The module comes from PYTHONPATH (ctest sets it to the build's python/ folder); GRANMIX_EXE is
the CLI built beside it, for the tests that compare the module with the command."""
import gzip
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import granmix

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def exe():
    e = os.environ.get("GRANMIX_EXE")
    if not e or not Path(e).is_file():
        pytest.fail("GRANMIX_EXE must name the granmix binary built with the module (ctest sets it)")
    return e


@pytest.fixture(scope="session")
def w1(tmp_path_factory):
    """The LAMMPS peer's W1 (1050 equal spheres at nu = 0.82) as an HDF5 snapshot."""
    d = tmp_path_factory.mktemp("w1")
    data = d / "w1.data"
    with gzip.open(REPO / "tests" / "data" / "packed_w1.data.gz", "rb") as f, open(data, "wb") as g:
        shutil.copyfileobj(f, g)
    s = granmix.read_lammps_data(data)
    path = d / "w1.h5"
    granmix.write_snapshot(path, s)
    return path


def fcc_lattice(cells=3, a=1e-3, overlap=0.01):
    """An FCC crystal of cells^3 unit cells (edge a, m), radius (1 + overlap) x half the
    nearest-neighbour distance a/sqrt(2): every sphere touches its 12 neighbours."""
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    grid = np.array([[i, j, k] for i in range(cells) for j in range(cells) for k in range(cells)], dtype=float)
    pos = ((grid[:, None, :] + basis[None, :, :]).reshape(-1, 3) + 0.25) * a
    n = len(pos)
    r = (1 + overlap) * a / (2 * np.sqrt(2))
    return {"position": pos, "radius": np.full(n, r), "species": np.zeros(n, dtype=np.int32),
            "box": np.full(3, cells * a)}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A skip is a failure unless its reason starts with "optional:" (as GRANMIX_OPTIONAL_SKIP
    in the C++ tests): a test that silently does not run is a defect."""
    outcome = yield
    rep = outcome.get_result()
    if rep.skipped:
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        if not str(reason).startswith("Skipped: optional:") and not str(reason).startswith("optional:"):
            rep.outcome = "failed"
