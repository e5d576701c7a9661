"""Snapshots through the module: an HDF5 round trip keeps every field, LAMMPS data read as the
CLI reads it, and a bad snapshot is refused before anything is written."""
import numpy as np
import pytest

import granmix


def random_snapshot(n=50, seed=3):
    rng = np.random.default_rng(seed)
    L = np.array([1e-2, 1.2e-2, 0.9e-2])
    return {"position": rng.random((n, 3)) * L, "radius": rng.uniform(2e-4, 5e-4, n),
            "species": (rng.random(n) < 0.3).astype(np.int32), "velocity": rng.normal(size=(n, 3)) * 1e-3,
            "box": L, "material": {"law": "hertz", "density": 2500.0, "hertz_stiffness": 2e12},
            "time": 1.25, "step": 4711, "stage": "test", "attributes": {"eq_passes": 1.0, "answer": 42.5}}


def test_round_trip_keeps_every_field(tmp_path):
    s = random_snapshot()
    p = tmp_path / "s.h5"
    granmix.write_snapshot(p, s)
    t = granmix.read_snapshot(p)
    np.testing.assert_array_equal(t["position"], s["position"])
    np.testing.assert_array_equal(t["radius"], s["radius"])
    np.testing.assert_array_equal(t["species"], s["species"])
    np.testing.assert_array_equal(t["velocity"], s["velocity"])
    np.testing.assert_array_equal(t["box"], s["box"])
    assert t["position"].shape == (50, 3) and t["species"].dtype == np.int32
    assert t["material"]["law"] == "hertz"
    assert t["material"]["density"] == 2500.0 and t["material"]["hertz_stiffness"] == 2e12
    assert t["material"]["stiffness"] == 5e8  # not given: the paper's value
    assert (t["time"], t["step"], t["stage"]) == (1.25, 4711, "test")
    assert t["attributes"] == {"eq_passes": 1.0, "answer": 42.5}
    # written again from what was read: the same arrays (a dict read is a dict to write)
    granmix.write_snapshot(tmp_path / "t.h5", t)
    u = granmix.read_snapshot(tmp_path / "t.h5")
    np.testing.assert_array_equal(u["position"], s["position"])


def test_keywords_and_defaults(tmp_path):
    p = tmp_path / "k.h5"
    granmix.write_snapshot(p, position=[[1e-3, 1e-3, 1e-3], [3e-3, 3e-3, 3e-3]], radius=[5e-4, 5e-4],
                           box=[4e-3, 4e-3, 4e-3])
    t = granmix.read_snapshot(p)
    np.testing.assert_array_equal(t["species"], [0, 0])
    assert t["velocity"].shape == (0, 3)


def test_lammps_data_matches_cli_import(w1, tmp_path, exe):
    import subprocess
    s = granmix.read_snapshot(w1)
    assert len(s["radius"]) == 1050
    out = tmp_path / "cli.h5"
    subprocess.run([exe, "import-lammps", str(w1).replace(".h5", ".data"), "--out", str(out), "--law", "linear",
                    "--stiffness", "5e8", "--viscosity", "1", "--background-viscosity", "0.1"], check=True,
                   capture_output=True)
    c = granmix.read_snapshot(out)
    np.testing.assert_array_equal(c["position"], s["position"])
    np.testing.assert_array_equal(c["radius"], s["radius"])


@pytest.mark.parametrize("field,value,message", [
    ("radius", lambda s: -s["radius"], "radius"),
    ("species", lambda s: s["species"][:-1], "species"),
    ("position", lambda s: s["position"][:, :2], "must have shape"),
    ("box", lambda s: s["box"][:2], "box"),
])
def test_bad_snapshot_is_refused_and_nothing_written(tmp_path, field, value, message):
    s = random_snapshot()
    s[field] = value(s)
    p = tmp_path / "bad.h5"
    with pytest.raises(ValueError, match=message):
        granmix.write_snapshot(p, s)
    assert list(tmp_path.iterdir()) == []


def test_unknown_keys_are_named(tmp_path):
    s = random_snapshot()
    s["positions"] = s["position"]
    with pytest.raises(ValueError, match="unknown key 'positions'"):
        granmix.write_snapshot(tmp_path / "x.h5", s)
    s = random_snapshot()
    s["material"] = {"stiffnes": 1.0}
    with pytest.raises(ValueError, match="unknown key 'stiffnes'"):
        granmix.write_snapshot(tmp_path / "x.h5", s)
