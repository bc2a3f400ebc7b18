"""Inject the seven bugs of the mutation study one at a time; each must be caught.

Run from the repository root: python tests/mutation/inject_known_bugs.py
"""

import sys

from mutants import caught

#: (name, file, original text, injected text, test that must fail)
BUGS = [
    (
        "sat phi^2",
        "toolkit/control/sliding_surfaces.py",
        "inv_phi = 1.0 / np.asarray(phi, dtype=float)",
        "inv_phi = 1.0 / np.asarray(phi, dtype=float) ** 2",
        "tests/properties/test_physical_properties.py::TestSwitchingLaws",
    ),
    (
        "nominal plant",
        "toolkit/study/experiment.py",
        "        conditions.model, substeps, conditions.disturbance",
        "        experiment.model, substeps, conditions.disturbance",
        "tests/properties/test_physical_properties.py::test_mismatched_plant_is_the_heavier_arm",
    ),
    (
        "ntsmc p/q inverted",
        "toolkit/control/ntsmc.py",
        "self._gamma = g.exponent",
        "self._gamma = 1.0 / g.exponent",
        "tests/properties/test_physical_properties.py::TestNTSMC",
    ),
    (
        "ct kp kd swapped",
        "toolkit/control/computed_torque.py",
        'self._kp = self._joint("kp")\n        self._kd = self._joint("kd")',
        'self._kp = self._joint("kd")\n        self._kd = self._joint("kp")',
        "tests/properties/test_physical_properties.py::test_computed_torque_error_dynamics",
    ),
    (
        "noise on true state",
        "toolkit/sim/loop.py",
        "qm, vm = measure(k, q, v)",
        "q, v = qm, vm = measure(k, q, v)",
        "tests/properties/test_physical_properties.py::test_noise_changes_only_what_the_controller_sees",
    ),
    (
        "coulomb sign",
        "toolkit/sim/friction.py",
        "return self.viscous * v + self.coulomb * np.sign(v)",
        "return self.viscous * v - self.coulomb * np.sign(v)",
        "tests/properties/test_physical_properties.py::test_coulomb_friction_dissipates",
    ),
    (
        "saturation upper only",
        "toolkit/control/saturation.py",
        "return np.clip(tau, self._lower, self.limit)",
        "return np.minimum(tau, self.limit)",
        "tests/properties/test_physical_properties.py::test_saturation_is_symmetric",
    ),
]
failures = 0
for name, path, old, new, test in BUGS:
    found, last = caught(path, old, new, test)
    print(f"{name:<24} {'CAUGHT' if found else 'MISSED'}  ({last})")
    failures += not found
sys.exit(1 if failures else 0)
