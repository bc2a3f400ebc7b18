"""Super-twisting's gain condition: the S-procedure on Moreno & Osorio's
quadratic Lyapunov function is exactly k₂ > L + 2L²/k₁² (no grid over ε)."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.control.sta import STA, STAGains, lyapunov_certified


def least_k2(k1, big_l):
    """L + 2L²/k₁², written out here (the module's own is tested against it)."""
    return big_l + 2.0 * big_l**2 / k1**2


def certificate_multiplier(k1, big_l):
    """The module's ε of the S-procedure (imported late: new here)."""
    from toolkit.control.sta import certificate_multiplier as own

    return own(k1, big_l)


def s_procedure(k1: float, k2: float, big_l: float, eps: float) -> np.ndarray:
    """The 3x3 matrix of sta.py's docstring, built from A and P (not the
    closed form)."""
    a = np.array([[-k1, 1.0], [-2.0 * k2, 0.0]])
    p = 0.5 * np.array([[4.0 * k2 + k1 * k1, -k1], [-k1, 2.0]])
    m = np.zeros((3, 3))
    m[:2, :2] = a.T @ p + p @ a
    m[0, 0] += 4.0 * eps * big_l * big_l
    m[:2, 2] = m[2, :2] = p[:, 1]
    m[2, 2] = -eps
    return m


def feasible_somewhere(k1: float, k2: float, big_l: float) -> bool:
    """Some ε of a wide log grid, or the closed form's own ε, proves it."""
    grid = np.logspace(-8, 8, 801)
    for eps in np.append(grid, certificate_multiplier(k1, big_l)):
        if np.linalg.eigvalsh(s_procedure(k1, k2, big_l, eps)).max() < 0.0:
            return True
    return False


def test_closed_form_is_the_s_procedure():
    """On random gains near the boundary, the closed form agrees with the
    matrix: above it the closed form's ε proves it, below it no ε does."""
    rng = np.random.default_rng(1)
    for _ in range(60):
        k1, big_l = 10 ** rng.uniform(-1, 2), 10 ** rng.uniform(-1, 2)
        bound = float(least_k2(k1, big_l))
        for k2 in (bound * 1.001, bound * 1.05, bound * 2.0):
            eps = float(certificate_multiplier(k1, big_l))
            assert np.linalg.eigvalsh(s_procedure(k1, k2, big_l, eps)).max() < 0.0
            assert lyapunov_certified(k1, k2, big_l)
        for k2 in (bound * 0.999, bound * 0.95):
            assert not feasible_somewhere(k1, k2, big_l)
            assert not lyapunov_certified(k1, k2, big_l)


def test_feasible_gains_the_old_grid_rejected():
    """k₁ = 0.2, L = 6, k₂ 11 % above the bound: feasible (main's ε grid said
    no, as for about 0.2 % of feasible gain sets)."""
    k1, big_l = 0.1997974424150878, 6.032298631937279
    k2 = 2033.8006802920318
    assert k2 / float(least_k2(k1, big_l)) == pytest.approx(1.1119, abs=1e-4)
    assert lyapunov_certified(k1, k2, big_l)
    eps = float(certificate_multiplier(k1, big_l))
    assert np.linalg.eigvalsh(s_procedure(k1, k2, big_l, eps)).max() < 0.0


def test_defaults_pass_ours_not_the_published_bound():
    """k₁ = 10, k₂ = 30, L = 10: 30 > L + 2L²/k₁² = 12, but 30 < 3L + 2L²/k₁²
    = 32 (Moreno & Osorio's published condition, more conservative)."""
    g = STAGains()
    k1, k2, big_l = (float(np.asarray(x)[0]) for x in (g.k1, g.k2, g.lipschitz))
    assert float(least_k2(k1, big_l)) == pytest.approx(12.0)
    assert lyapunov_certified(k1, k2, big_l)
    assert not k2 > 3 * big_l + 2 * big_l**2 / k1**2


@pytest.mark.parametrize("big_l", [1.0, 10.0, 100.0])
def test_levants_setting_is_not_certified_by_this_check(big_l):
    """k₁ = 1.5√L, k₂ = 1.1L: 1.1L < L + 2L/2.25 = 1.89L (proven by Seeber &
    Horn 2017, not by this quadratic function)."""
    k1, k2 = 1.5 * np.sqrt(big_l), 1.1 * big_l
    assert float(least_k2(k1, big_l)) == pytest.approx(big_l * (1 + 2 / 2.25))
    assert not lyapunov_certified(k1, k2, big_l)
    assert not feasible_somewhere(k1, k2, big_l)


def test_module_bound_is_the_closed_form():
    """sta.least_k2 is L + 2L²/k₁², per joint."""
    from toolkit.control.sta import least_k2 as own

    np.testing.assert_allclose(own([10.0, 2.0], 10.0), [12.0, 60.0])


def test_warning_names_the_k2_needed():
    """The warning states the closed form and the least k₂ for the gains."""
    text = STA.gain_warning(STAGains(k1=10.0, k2=11.0))
    assert text is not None
    assert "k2 > L + 2 L^2/k1^2" in text and "use k2 > 12 " in text
    assert STA.gain_warning(STAGains(k1=10.0, k2=12.01)) is None
