"""analyze and contacts through the module: an FCC crystal has coordination 12 exactly, and on
W1 the module gives what `granmix analyze` / `granmix contacts` print (the same library calls)."""
import json
import math
import subprocess

import numpy as np
import pytest

import granmix
from conftest import fcc_lattice


def test_fcc_lattice_has_coordination_12():
    s = fcc_lattice(cells=3, overlap=0.01)
    a = granmix.analyze(s, per_particle=True)
    assert a["N"] == 108 and a["N_A_total"] == 108 and a["N_B_total"] == 0
    assert a["contacts"] == 108 * 12 // 2
    assert a["C"] == 12.0 and a["C_star"] == 12.0 and a["N4"] == 108
    np.testing.assert_array_equal(a["contacts_per_particle"], np.full(108, 12))
    assert a["non_rattler"].dtype == bool and a["non_rattler"].all()
    # FCC packing fraction pi/(3 sqrt 2) with radii 1% larger than touching
    assert a["nu"] == pytest.approx(math.pi / (3 * math.sqrt(2)) * 1.01 ** 3, rel=1e-12)
    # isotropic: the fabric is F_v/3 times the identity
    assert a["fabric"].shape == (3, 3)
    np.testing.assert_allclose(a["fabric"], np.eye(3) * a["Fv"] / 3, rtol=1e-12, atol=1e-12 * a["Fv"])
    assert math.isnan(a["r_B"])  # no B: NaN, as the CLI's null


def test_fcc_contacts_table():
    s = fcc_lattice(cells=3, overlap=0.01)
    c = granmix.contacts(s)
    i, j, ov = (np.asarray(c[k]) for k in ("i", "j", "overlap"))
    assert len(i) == 648 and np.all(i < j)
    d = 1e-3 / math.sqrt(2)
    np.testing.assert_allclose(ov, 2 * 1.01 * d / 2 - d, rtol=1e-9)
    if granmix.TABLES == "pandas":
        import pandas as pd
        assert isinstance(c, pd.DataFrame) and list(c.columns) == ["i", "j", "overlap"]


def test_simple_cubic_is_all_rattlers():
    # 6 contacts each, but with min_contacts = 7 nobody is stable
    pos = np.array([[i, j, k] for i in range(4) for j in range(4) for k in range(4)], float) * 1e-3 + 5e-4
    s = {"position": pos, "radius": np.full(64, 0.505e-3), "box": np.full(3, 4e-3)}
    assert granmix.analyze(s)["C"] == 6.0
    a = granmix.analyze(s, min_contacts=7)
    assert a["N4"] == 0 and a["C_star"] == 0.0


def test_w1_matches_cli(w1, exe):
    cli = json.loads(subprocess.run([exe, "analyze", str(w1)], check=True, capture_output=True,
                                    text=True).stdout.strip().splitlines()[-1])
    py = granmix.analyze(w1)
    assert py["N"] == 1050 and py["contacts"] > 3000
    for k, v in cli.items():
        if k in ("seconds", "snapshot"):
            continue
        if isinstance(v, list):
            np.testing.assert_array_equal(np.asarray(py[k], float), np.asarray(v, float), err_msg=k)
        elif v is None:
            assert math.isnan(py[k]), k
        else:
            assert py[k] == v, k
    out = subprocess.run([exe, "contacts", str(w1)], check=True, capture_output=True, text=True).stdout
    assert len(granmix.contacts(w1)["i"]) == json.loads(out.strip().splitlines()[-1])["contacts"]
