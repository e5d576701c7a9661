"""A tiny run through the module (the runner tests' smallest: 120 A + 6 B, one state at
nu = 0.80): its results read back as tables, consistent with the analysis of its snapshot."""
import math

import numpy as np
import pytest

import granmix

TINY = "[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\n"


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "tiny"
    return granmix.run(TINY, out)


def col(t, k):
    return np.asarray(t[k])


def test_tiny_run_results(tiny):
    st = tiny["states"]
    assert len(col(st, "nu")) == 1
    assert col(st, "nu")[0] == pytest.approx(0.80, abs=1e-9)
    assert col(st, "N_A_total")[0] == 120 and col(st, "N_B_total")[0] == 6
    assert 0.6 < col(st, "nu_c")[0] < 0.7
    assert col(st, "K")[0] > 0 and col(st, "C_star")[0] > 6
    assert len(col(tiny["pv"], list(tiny["pv"].keys())[0])) > 10  # the p-V curve
    assert set(tiny["snapshots"]) == {0.8}
    assert "n_a = 120" in tiny["config"]
    assert tiny["run"]["version"] == granmix.__version__


def test_state_snapshot_analysis_matches_row(tiny):
    snap = tiny["snapshots"][0.8]
    a = granmix.analyze(snap)
    row = {k: col(tiny["states"], k)[0] for k in ("C_star", "nu_star", "N4")}
    assert a["C_star"] == pytest.approx(row["C_star"], rel=1e-12)
    assert a["nu_star"] == pytest.approx(row["nu_star"], rel=1e-12)
    assert a["N4"] == row["N4"]


def test_modulus_of_the_state(tiny):
    snap = tiny["snapshots"][0.8]
    m = granmix.modulus(snap, TINY, method="linear")
    assert m["K_linear_ok"] and m["K_method"] == "linear"
    # the row's linear K (the cross-check column) is the same computation on the same state
    assert m["K_linear"] == pytest.approx(col(tiny["states"], "K_linear")[0], rel=1e-9)


def test_rerun_resumes_without_work(tiny):
    again = granmix.run(TINY, tiny["out"])
    np.testing.assert_array_equal(col(again["states"], "K"), col(tiny["states"], "K"))


def test_other_config_in_same_dir_is_refused(tiny):
    with pytest.raises((RuntimeError, ValueError), match="n_b"):
        granmix.run(TINY.replace("n_b = 6", "n_b = 7"), tiny["out"])
