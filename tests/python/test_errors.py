"""Errors of the library arrive as Python exceptions carrying its message."""
import pytest

import granmix
from conftest import fcc_lattice


def test_missing_file_names_it(tmp_path):
    p = tmp_path / "nothing.h5"
    with pytest.raises(RuntimeError, match="nothing.h5"):
        granmix.read_snapshot(p)


def test_not_a_snapshot(tmp_path):
    p = tmp_path / "text.h5"
    p.write_text("this is not HDF5\n")
    with pytest.raises(RuntimeError, match="text.h5"):
        granmix.read_snapshot(p)
    with pytest.raises(RuntimeError, match="text.h5"):
        granmix.analyze(p)


def test_unknown_detector():
    with pytest.raises(ValueError, match="detector"):
        granmix.analyze(fcc_lattice(2), detector="octree")


def test_bad_config_key_is_named(tmp_path):
    with pytest.raises(ValueError, match="n_aa"):
        granmix.config_toml("[mixture]\nn_aa = 3\n")
    with pytest.raises(ValueError, match="no_such.toml"):
        granmix.config_toml(str(tmp_path / "no_such.toml"))
    with pytest.raises(ValueError, match="n_a"):
        granmix.run("[mixture]\nn_a = -5\n", tmp_path / "run")
    assert not (tmp_path / "run").exists()  # a start that fails leaves nothing


def test_bad_modulus_method(tmp_path):
    with pytest.raises(ValueError, match="linear \\| perturbation \\| both"):
        granmix.modulus(fcc_lattice(2), method="energy")
