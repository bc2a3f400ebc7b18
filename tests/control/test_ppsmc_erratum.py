"""Errata whose proof needs a closed-loop run (the others sit beside the
functions they concern; docs/errata.md lists them all)."""

import numpy as np

import toolkit.control.prescribed_performance as pp
from toolkit.control import PPSMC, Acceleration, PPSMCGains
from toolkit.exceptions import BoundViolation
from toolkit.sim.simulation import simulate


class PrintedEq65(PPSMC):
    """PPSMC with eq. (65) as printed: c z for c ż and +k5 s + k6 sign(s)
    inside the bracket (ϑ2 and ṙ corrected, so only eq. 65 is on trial)."""

    def acceleration(self, t, e, de, a_d, terms=None):
        env = pp.performance_envelope(t, self._psi0, self._psi_inf, self._mu)
        if not np.all(np.abs(e) < self._delta * env.psi):
            return super().acceleration(t, e, de, a_d, terms)  # raises the bound exit
        z = pp.transform_error(e, env.psi, self._delta)
        r = pp.transform_gain(e, env.psi, self._delta)
        th1 = pp.theta1(e, de, env.psi, env.dpsi)
        th2 = pp.theta2(e, de, env.psi, env.dpsi, env.ddpsi)
        dr = pp.transform_gain_rate(e, de, env.psi, env.dpsi, self._delta)
        s = r * th1 + self._c * z
        bracket = dr * th1 + self._c * z - self._k5 * s - self._k6 * np.sign(s)
        return Acceleration(a_d - th2 - bracket / r, s, self._delta * env.psi)


def first_second(reference):
    return reference.head(1001)


class TestEq65:
    def test_printed_law_leaves_its_bound(self, model, q0, reference):
        """Eq. (65) as printed drives the error out of ±δψ(t) within 1 s,
        while eqs. (61)-(62) keep it inside on the same run."""
        ref = first_second(reference)
        v0 = np.zeros(2)
        printed = simulate(model, PrintedEq65(model, PPSMCGains()), ref, q0, v0)
        fixed = simulate(model, PPSMC(model, PPSMCGains()), ref, q0, v0)
        assert printed.diverged and printed.divergence.time < 1.0
        assert isinstance(printed.divergence, BoundViolation)
        assert not fixed.diverged
        assert np.all(np.abs(fixed.q - fixed.q_d) < fixed.bound)
