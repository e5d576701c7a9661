"""certify, modulus and pores on W1 through the module, against the CLI's output."""
import json
import subprocess

import numpy as np
import pytest

import granmix


def last_json(exe, *args):
    r = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not granmix.HAVE_SUNDIALS, reason="optional: built without SUNDIALS (GRANMIX_WITH_SUNDIALS=OFF)")
def test_certify_matches_cli(w1, exe):
    py = granmix.certify(w1)
    cli = last_json(exe, "certify", w1)
    for k in ("passes", "converged", "non_rattlers", "contacts", "iterations"):
        assert py[k] == cli[k], k
    for k in ("K", "K_AA", "residual_before", "P"):
        assert py[k] == pytest.approx(cli[k], rel=1e-9), k
    assert py["modulus_ok"] and py["K"] > 0
    assert py["polished_position"].shape == (0, 3)  # not asked for
    pol = granmix.certify(w1, polish=True)
    assert pol["converged"] and pol["polished_position"].shape == (1050, 3)
    # the polish moves the particles by far less than the mean overlap, and K barely
    d = np.abs(pol["polished_position"] - granmix.read_snapshot(w1)["position"])
    L = granmix.read_snapshot(w1)["box"]
    d = np.minimum(d, L - d)
    assert d.max() < pol["mean_overlap"]
    assert pol["K"] == pytest.approx(py["K"], rel=1e-3)


def test_linear_modulus_matches_cli(w1, exe):
    py = granmix.modulus(w1, method="linear")
    cli = last_json(exe, "modulus", w1, "--method", "linear")
    assert py["K_linear"] == pytest.approx(cli["K_linear"], rel=1e-12)
    assert py["K"] == py["K_linear"] and py["K_linear_ok"]


def test_elastic_matches_cli(w1, exe):
    py = granmix.elastic(w1)
    cli = last_json(exe, "elastic", w1)
    assert py["C"].shape == (6, 6)
    np.testing.assert_allclose(py["C"], np.array(cli["C"]), rtol=1e-12)
    for k in ("K", "G", "anisotropy", "p", "nu"):
        assert py[k] == pytest.approx(cli[k], rel=1e-12), k
    # K of the tensor is the linear-response K; K, G in Pa, K_reduced in the law's unit
    lin = granmix.modulus(w1, method="linear")
    assert py["K_reduced"] == pytest.approx(lin["K_linear"], rel=1e-9)
    assert py["K"] == pytest.approx((py["C"][:3, :3]).sum() / 9, rel=1e-12)
    assert 0 < py["G"] < py["K"]
    with pytest.raises(ValueError, match="method"):
        granmix.elastic(w1, method="shear")


@pytest.mark.skipif(not granmix.HAVE_PORES, reason="optional: built without CGAL (GRANMIX_WITH_PORES=OFF)")
def test_pores_match_cli(w1, exe):
    py = granmix.pores(w1, species="A")
    cli = last_json(exe, "pores", w1, "--species", "A")
    for k in ("bodies", "throats", "cells", "facets", "open_bodies"):
        assert py[k] == cli[k], k
    assert py["void_fraction"] == pytest.approx(cli["void_fraction"], rel=1e-12)
    r = np.asarray(py["body_table"]["radius"])
    assert len(r) == py["bodies"] and r.max() == pytest.approx(cli["body_radius"]["max"], rel=1e-12)
    assert 0 < py["void_fraction"] < 0.2
