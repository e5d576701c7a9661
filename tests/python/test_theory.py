"""granmix.theory: the library's predictions (theory.hpp) with the paper's numbers."""
import math

import numpy as np
import pytest

from granmix import theory as th


def test_paper_constants():
    assert th.nu_c2() == pytest.approx(0.6783, abs=1e-12)
    assert th.beta_min(0.05) == pytest.approx(0.05 / 1.05)
    assert th.lambda_exact() == pytest.approx(3 * (1 - math.sqrt(3) / 2))
    assert th.LAMBDA_FIT == 0.4 and th.P0_STAR == 0.043


def test_vectorised_size_ratio():
    b = np.array([th.beta_min(0.05), 0.5, 0.957])
    r = th.size_ratio_from_beta(0.05, b)
    assert r.shape == (3,)
    assert r[0] == pytest.approx(1.0)
    np.testing.assert_allclose(r, 0.05 ** (1 / 3) * ((1 - b) / b) ** (1 / 3))


def test_nu_c_fit_recovers_a_line():
    bmin = th.beta_min(0.05)
    b = np.linspace(bmin, 0.95, 12)
    nu_c = th.nu_c_linear(b, bmin, 0.646, 0.69)
    nu_c[3] = np.nan  # skipped
    assert th.fit_nu_c1(b, nu_c, bmin) == pytest.approx(0.69, abs=1e-12)


def test_g3_of_equal_spheres_is_one():
    assert th.g3(1.0, 1.0, 0.3) == pytest.approx(1.0)
    assert th.Omega(1.0, 1.0) == pytest.approx(2 * math.pi * (1 - math.sqrt(3) / 2))


def test_contact_duration():
    import granmix
    r = 1.5e-3
    m = 2000 * 4 / 3 * math.pi * r ** 3 / 2
    assert granmix.contact_duration(r, r) == pytest.approx(math.pi / math.sqrt(5e8 / m - (1 / (2 * m)) ** 2), rel=1e-12)
