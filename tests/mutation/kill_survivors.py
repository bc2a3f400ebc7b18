"""Put back each survivor of the issue #26 mutation run that a test was added for.

Run from the repository root: python tests/mutation/kill_survivors.py [names...]

Each entry is a mutant mutmut reported as surviving (docs/testing.md,
"Mutation run of the new modules"), written out as a text edit, and the test
added for it; the script applies the edit, runs the test (it must fail), and
restores the file. Exit 1 when a mutant is not caught.
"""

import sys

from mutants import caught

#: (mutmut's mutant name, file, original text, mutated text, test that must fail)
MUTANTS = [
    (
        "control.asmc.ASMC.next_state__mutmut_5",
        "toolkit/control/asmc.py",
        "self._rate * size * np.sign(size - self._eps)",
        "self._rate * size / np.sign(size - self._eps)",
        "tests/control/test_law_edges.py::TestASMCAdaptation",
    ),
    (
        "control.asmc.ASMC.next_state__mutmut_6",
        "toolkit/control/asmc.py",
        "self._rate * size * np.sign(size - self._eps)",
        "self._rate / size * np.sign(size - self._eps)",
        "tests/control/test_law_edges.py::TestASMCAdaptation",
    ),
    (
        "control.asmc.ASMC.next_state__mutmut_7",
        "toolkit/control/asmc.py",
        "dt * self._rate * size",
        "dt / self._rate * size",
        "tests/control/test_law_edges.py::TestASMCAdaptation",
    ),
    (
        "control.asmc.ASMC.next_state__mutmut_9",
        "toolkit/control/asmc.py",
        "np.sign(size - self._eps)",
        "np.sign(size + self._eps)",
        "tests/control/test_law_edges.py::TestASMCAdaptation",
    ),
    (
        "control.asmc.ASMCGains.validate__mutmut_8",
        "toolkit/control/asmc.py",
        "if not np.all(low < high):",
        "if not np.all(low <= high):",
        "tests/control/test_law_edges.py::TestASMCAdaptation",
    ),
    (
        "control.ntsmc.NTSMCGains.validate__mutmut_3",
        "toolkit/control/ntsmc.py",
        "if not 1 < self.p / self.q < 2:",
        "if not 1 <= self.p / self.q < 2:",
        "tests/control/test_law_edges.py::test_ntsmc_exponent_bounds_are_open",
    ),
    (
        "control.ntsmc.NTSMCGains.validate__mutmut_6",
        "toolkit/control/ntsmc.py",
        "if not 1 < self.p / self.q < 2:",
        "if not 1 < self.p / self.q < 3:",
        "tests/control/test_law_edges.py::test_ntsmc_exponent_bounds_are_open",
    ),
    (
        "control.saturation.TorqueLimit.clipped_joints__mutmut_3",
        "toolkit/control/saturation.py",
        "return np.abs(self._check(tau)) > self.limit\n",
        "return np.abs(self._check(tau)) >= self.limit\n",
        "tests/control/test_law_edges.py::test_torque_at_its_limit_is_not_clipped",
    ),
    (
        "control.sampled_layer.round_up__mutmut_17",
        "toolkit/control/sampled_layer.py",
        "value * scale * (1 - 1e-12)",
        "value * scale / (1 - 1e-12)",
        (
            "tests/control/test_law_edges.py::test_round_up_keeps_a_valu"
            "e_that_has_its_digits"
        ),
    ),
    (
        "control.sampled_layer.round_up__mutmut_19",
        "toolkit/control/sampled_layer.py",
        "value * scale * (1 - 1e-12)",
        "value * scale * (1 + 1e-12)",
        (
            "tests/control/test_law_edges.py::test_round_up_keeps_a_valu"
            "e_that_has_its_digits"
        ),
    ),
    (
        "sim.sensing.Sensing.unused_fields__mutmut_4",
        "toolkit/sim/sensing.py",
        '{"levant_lipschitz": "levant", "fd_cutoff": "fd"}',
        '{"levant_lipschitz": "XXlevantXX", "fd_cutoff": "fd"}',
        "tests/control/test_law_edges.py::"
        "test_sensing_names_exactly_the_settings_its_source_ignores",
    ),
    (
        "control.sta.STA.next_state__mutmut_3",
        "toolkit/control/sta.py",
        "dt * self._k2 * np.sign(held.s)",
        "dt * self._k2 / np.sign(held.s)",
        "tests/control/test_law_edges.py::TestSTAAtZero",
    ),
    (
        "control.sta.STA.acceleration__mutmut_10",
        "toolkit/control/sta.py",
        "np.sqrt(np.abs(s)) * np.sign(s)",
        "np.sqrt(np.abs(s)) / np.sign(s)",
        "tests/control/test_law_edges.py::TestSTAAtZero",
    ),
    (
        "control.sta.lyapunov_certified__mutmut_7",
        "toolkit/control/sta.py",
        "return np.asarray(k2 > least_k2(k1, big_l))",
        "return np.asarray(k2 >= least_k2(k1, big_l))",
        "tests/control/test_law_edges.py::test_sta_certificate_is_strict",
    ),
    (
        "control.sta.STA.sliding_curve__mutmut_2",
        "toolkit/control/sta.py",
        '        """ė = -λe."""\n        return -gains',
        '        """ė = -λe."""\n        return +gains',
        "tests/control/test_law_edges.py::test_sliding_curve_is_the_surface_zero",
    ),
    (
        "control.asmc.ASMC.sliding_curve (no test reached it)",
        "toolkit/control/asmc.py",
        '        """ė = -λe."""\n        return -gains',
        '        """ė = -λe."""\n        return +gains',
        "tests/control/test_law_edges.py::test_sliding_curve_is_the_surface_zero",
    ),
    (
        "control.sampled_layer.LayerCondition.min_width__mutmut_26",
        "toolkit/control/sampled_layer.py",
        "np.where(room > 0, switch /",
        "np.where(room >= 0, switch /",
        "tests/control/test_law_edges.py::TestLayerWidthEdges",
    ),
    (
        "control.sampled_layer.LayerCondition.min_width__mutmut_27",
        "toolkit/control/sampled_layer.py",
        "np.where(room > 0, switch /",
        "np.where(room > 1, switch /",
        "tests/control/test_law_edges.py::TestLayerWidthEdges",
    ),
    (
        "control.sampled_layer.LayerCondition.min_width__mutmut_36",
        "toolkit/control/sampled_layer.py",
        "np.where(room > 0, room, 1.0)",
        "np.where(room > 1, room, 1.0)",
        "tests/control/test_law_edges.py::TestLayerWidthEdges",
    ),
    (
        "control.observer._Observed.check_sampling__mutmut_7",
        "toolkit/control/observer.py",
        "if not worst < 1.0:",
        "if not worst <= 1.0:",
        "tests/control/test_law_edges.py::test_observer_refuses_l_ts_of_exactly_one",
    ),
    (
        "control.observer._Observed.acceleration__mutmut_3",
        "toolkit/control/observer.py",
        "self.law.acceleration(self, t, e, de, a_d, terms)",
        "self.law.acceleration(self, None, e, de, a_d, terms)",
        (
            "tests/control/test_law_edges.py::test_prescribed_bound_pass"
            "es_through_the_robust_and_observed_laws"
        ),
    ),
    (
        "control.observer._Observed.acceleration__mutmut_16",
        "toolkit/control/observer.py",
        "self._observer_gain), s, bound",
        "self._observer_gain), s, None",
        (
            "tests/control/test_law_edges.py::test_prescribed_bound_pass"
            "es_through_the_robust_and_observed_laws"
        ),
    ),
    (
        "control.robust_ppsmc.RobustPPSMC.acceleration__mutmut_2",
        "toolkit/control/robust_ppsmc.py",
        "super().acceleration(t, e, de, a_d, terms)",
        "super().acceleration(None, e, de, a_d, terms)",
        (
            "tests/control/test_law_edges.py::test_prescribed_bound_pass"
            "es_through_the_robust_and_observed_laws"
        ),
    ),
    (
        "control.robust_ppsmc.RobustPPSMC.acceleration__mutmut_14",
        "toolkit/control/robust_ppsmc.py",
        "self.switching(s), s, bound)",
        "self.switching(s), s, None)",
        (
            "tests/control/test_law_edges.py::test_prescribed_bound_pass"
            "es_through_the_robust_and_observed_laws"
        ),
    ),
    (
        "sim.sensing.velocity_estimator__mutmut_3",
        "toolkit/sim/sensing.py",
        "isinstance(settings, Sensing)\n        or not isinstance",
        "isinstance(settings, Sensing)\n        and not isinstance",
        "tests/control/test_law_edges.py::TestVelocityEstimatorArguments",
    ),
    (
        "sim.sensing.velocity_estimator__mutmut_11",
        "toolkit/sim/sensing.py",
        "or nv < 1\n",
        "or nv <= 1\n",
        "tests/control/test_law_edges.py::TestVelocityEstimatorArguments",
    ),
    (
        "sim.sensing.velocity_estimator__mutmut_12",
        "toolkit/sim/sensing.py",
        "or nv < 1\n",
        "or nv < 2\n",
        "tests/control/test_law_edges.py::TestVelocityEstimatorArguments",
    ),
    (
        "task.ik.grid._track_pose_redundant__mutmut_6",
        "toolkit/task/ik/grid.py",
        "float(times[1] - times[0]) if count > 1 else 1e-3\n    stages",
        "float(times[1] + times[0]) if count > 1 else 1e-3\n    stages",
        (
            "tests/task/test_path_ik.py::test_redundant_pose_ik_on_a_late_grid"
            "_keeps_its_step_and_fields"
        ),
    ),
    (
        "task.ik.grid._track_pose_redundant__mutmut_67",
        "toolkit/task/ik/grid.py",
        "t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=now.p",
        "t=times, q=q_out, v=v_out, a=a_out, frame=None, position=now.p",
        (
            "tests/task/test_path_ik.py::test_redundant_pose_ik_on_a_late_grid"
            "_keeps_its_step_and_fields"
        ),
    ),
    (
        "task.ik.grid._track_pose_redundant__mutmut_68",
        "toolkit/task/ik/grid.py",
        "t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=now.p",
        "t=times, q=q_out, v=v_out, a=a_out, frame=frame, position=None",
        (
            "tests/task/test_path_ik.py::test_redundant_pose_ik_on_a_late_grid"
            "_keeps_its_step_and_fields"
        ),
    ),
    (
        "task.ik.grid._batched_solve__mutmut_6",
        "toolkit/task/ik/grid.py",
        'np.einsum("kij,kj->ki", np.linalg.pinv(matrices), rhs)',
        "np.einsum(None, np.linalg.pinv(matrices), rhs)",
        "tests/task/test_path_ik.py::test_batched_solve_falls_back_to_the_pseudo_inverse",
    ),
    (
        "task.ik.grid._batched_solve__mutmut_8",
        "toolkit/task/ik/grid.py",
        'np.einsum("kij,kj->ki", np.linalg.pinv(matrices), rhs)',
        'np.einsum("kij,kj->ki", np.linalg.pinv(matrices), None)',
        "tests/task/test_path_ik.py::test_batched_solve_falls_back_to_the_pseudo_inverse",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_63",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = None\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.stream.StreamingReference._produce_exact__mutmut_74",
        "toolkit/task/ik/stream.py",
        "if sigma[self.rank - 1] < tol:",
        "if sigma[self.rank - 2] < tol:",
        "tests/task/test_streaming_reference.py::test_exact_mode_stops_at_the_singularity",
    ),
    (
        "task.ik.stream.StreamingReference._produce_exact__mutmut_77",
        "toolkit/task/ik/stream.py",
        "                self._check_regular(jac, t)\n            pinv",
        "                self._check_regular(jac, None)\n            pinv",
        "tests/task/test_streaming_reference.py::test_exact_mode_stops_at_the_singularity",
    ),
    (
        "task.ik.stream.StreamingReference._check_regular__mutmut_8",
        "toolkit/task/ik/stream.py",
        "if sigma[self.rank - 1] < self.singular_tol:",
        "if sigma[self.rank - 2] < self.singular_tol:",
        "tests/task/test_streaming_reference.py::test_exact_mode_stops_at_the_singularity",
    ),
    (
        "task.ik.stream.StreamingReference._stages__mutmut_6",
        "toolkit/task/ik/stream.py",
        "PathIKSettings(self.singular_tol, self.task_gain, self.posture_gain)",
        "PathIKSettings(self.task_gain, self.posture_gain)",
        "tests/task/test_streaming_reference.py::test_redundant_mode_uses_its_own_gains",
    ),
    (
        "task.ik.stream.StreamingReference._stages__mutmut_8",
        "toolkit/task/ik/stream.py",
        "PathIKSettings(self.singular_tol, self.task_gain, self.posture_gain)",
        "PathIKSettings(self.singular_tol, self.task_gain, )",
        "tests/task/test_streaming_reference.py::test_redundant_mode_uses_its_own_gains",
    ),
    (
        "task.ik.stream.StreamingReference._stages__mutmut_7",
        "toolkit/task/ik/stream.py",
        "PathIKSettings(self.singular_tol, self.task_gain, self.posture_gain)",
        "PathIKSettings(self.singular_tol, self.posture_gain)",
        "tests/task/test_streaming_reference.py::test_redundant_mode_uses_its_own_gains",
    ),
    (
        "control.asmc.ASMC.next_state__mutmut_12",
        "toolkit/control/asmc.py",
        "np.clip(gain, self._k_min, self._k_max)",
        "np.clip(gain, None, self._k_max)",
        "tests/control/test_law_edges.py::TestASMCAdaptation",
    ),
    (
        "sim.sensing.Sensing.unused_fields__mutmut_5",
        "toolkit/sim/sensing.py",
        '{"levant_lipschitz": "levant", "fd_cutoff": "fd"}',
        '{"levant_lipschitz": "LEVANT", "fd_cutoff": "fd"}',
        (
            "tests/control/test_law_edges.py::test_sensing_names_exactly"
            "_the_settings_its_source_ignores"
        ),
    ),
    (
        "task.ik.stream.StreamingReference._check_knot__mutmut_9",
        "toolkit/task/ik/stream.py",
        "if any(x < low or x > high for",
        "if any(x < low and x > high for",
        "tests/task/test_streaming_reference.py::test_a_knot_outside_the_joint_limits_is_refused",
    ),
    (
        "task.ik.stream.StreamingReference._check_knot__mutmut_15",
        "toolkit/task/ik/stream.py",
        "np.flatnonzero((q < self._lower) | (q > self._upper))",
        "np.flatnonzero((q < self._lower) & (q > self._upper))",
        "tests/task/test_streaming_reference.py::test_a_knot_outside_the_joint_limits_is_refused",
    ),
    (
        "task.ik.stream.StreamingReference._check_knot__mutmut_18",
        "toolkit/task/ik/stream.py",
        "(q > self._upper))[0])",
        "(q > self._upper))[1])",
        "tests/task/test_streaming_reference.py::test_a_knot_outside_the_joint_limits_is_refused",
    ),
    (
        "task.ik.stream.StreamingReference.at__mutmut_44",
        "toolkit/task/ik/stream.py",
        "b[0, 4], b[0, 5] = s, s2, s3, s2 * s2, s3 * s2",
        "b[0, 4], b[1, 5] = s, s2, s3, s2 * s2, s3 * s2",
        "tests/task/test_streaming_reference.py::test_the_quintic_meets_the_next_knot",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_64",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(None, frame, q, rotation, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_65",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, None, q, rotation, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_66",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, frame, None, rotation, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_67",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, frame, q, None, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_68",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, frame, q, rotation, None)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_69",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(frame, q, rotation, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_70",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, q, rotation, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_71",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, frame, rotation, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_72",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, frame, q, position)\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.solve.solve_pose_ik__mutmut_73",
        "toolkit/task/ik/solve.py",
        "    error = pose_error(model, frame, q, rotation, position)\n    raise",
        "    error = pose_error(model, frame, q, rotation, )\n    raise",
        "tests/task/test_path_ik.py::test_unreachable_pose_is_refused_with_its_residual",
    ),
    (
        "task.ik.grid._track_pose_redundant__mutmut_73",
        "toolkit/task/ik/grid.py",
        "a=a_out, frame=frame, position=now.p",
        "a=a_out, position=now.p",
        (
            "tests/task/test_path_ik.py::test_redundant_pose_ik_on_a_late_grid"
            "_keeps_its_step_and_fields"
        ),
    ),
    (
        "task.ik.grid._track_pose_redundant__mutmut_74",
        "toolkit/task/ik/grid.py",
        "a=a_out, frame=frame, position=now.p",
        "a=a_out, frame=frame, ",
        (
            "tests/task/test_path_ik.py::test_redundant_pose_ik_on_a_late_grid"
            "_keeps_its_step_and_fields"
        ),
    ),
    (
        "task.ik.stream.StreamingReference.__init____mutmut_75",
        "toolkit/task/ik/stream.py",
        "self._interval = -1",
        "self._interval = +1",
        "tests/task/test_streaming_reference.py::test_the_first_call_may_be_past_the_first_interval",
    ),
    (
        "task.ik.stream._count__mutmut_2",
        "toolkit/task/ik/stream.py",
        "if isinstance(value, bool) or int(value) != value or value < least:",
        "if isinstance(value, bool) and int(value) != value or value < least:",
        "tests/task/test_streaming_reference.py::test_the_least_counts_are_accepted",
    ),
    (
        "task.ik.stream._count__mutmut_5",
        "toolkit/task/ik/stream.py",
        "or int(value) != value or value < least:",
        "or int(value) != value or value <= least:",
        "tests/task/test_streaming_reference.py::test_the_least_counts_are_accepted",
    ),
    (
        "task.ik.stream.StreamingSettings.__post_init____mutmut_57",
        "toolkit/task/ik/stream.py",
        '_count(self.lead, "lead", 3)',
        '_count(self.lead, "lead", 4)',
        "tests/task/test_streaming_reference.py::test_the_least_counts_are_accepted",
    ),
    (
        "task.ik.stream.StreamingSettings.__post_init____mutmut_74",
        "toolkit/task/ik/stream.py",
        '_count(self.chunk, "chunk", 1)',
        '_count(self.chunk, "chunk", 2)',
        "tests/task/test_streaming_reference.py::test_the_least_counts_are_accepted",
    ),
    (
        "task.ik.stream.StreamingReference.__init____mutmut_46",
        "toolkit/task/ik/stream.py",
        "limits = model.bounded_coordinates",
        "limits = None",
        "tests/task/test_streaming_reference.py::test_a_knot_outside_the_joint_limits_is_refused",
    ),
    (
        "task.ik.stream.StreamingReference.__init____mutmut_56",
        "toolkit/task/ik/stream.py",
        "np.where(limits, model.upper_limits, np.inf)",
        "np.where(None, model.upper_limits, np.inf)",
        "tests/task/test_streaming_reference.py::test_a_knot_outside_the_joint_limits_is_refused",
    ),
    (
        "task.ik.grid._track_redundant__mutmut_91",
        "toolkit/task/ik/grid.py",
        (
            "bad = np.flatnonzero(sigma[:, rank - 1] < singular_tol)\n"
            "    if bad.size:\n"
            "        k = int(bad[0])\n"
            "        _check_regular(sigma[k], rank, singular_tol, times[k"
            "], positions[k], frame)\n"
            "    if basis"
        ),
        (
            "bad = np.flatnonzero(None)\n"
            "    if bad.size:\n"
            "        k = int(bad[0])\n"
            "        _check_regular(sigma[k], rank, singular_tol, times[k"
            "], positions[k], frame)\n"
            "    if basis"
        ),
        "tests/task/test_path_ik.py::test_singular_line_of_a_redundant_arm",
    ),
    (
        "task.ik.grid._track_redundant__mutmut_93",
        "toolkit/task/ik/grid.py",
        (
            "sigma[:, rank - 1] < singular_tol)\n"
            "    if bad.size:\n"
            "        k = int(bad[0])\n"
            "        _check_regular(sigma[k], rank, singular_tol, times[k"
            "], positions[k], frame)\n"
            "    if basis"
        ),
        (
            "sigma[:, rank - 2] < singular_tol)\n"
            "    if bad.size:\n"
            "        k = int(bad[0])\n"
            "        _check_regular(sigma[k], rank, singular_tol, times[k"
            "], positions[k], frame)\n"
            "    if basis"
        ),
        "tests/task/test_path_ik.py::test_singular_line_of_a_redundant_arm",
    ),
    (
        "task.ik.grid._track_redundant__mutmut_101",
        "toolkit/task/ik/grid.py",
        (
            "        _check_regular(sigma[k], rank, singular_tol, times[k"
            "], positions[k], frame)\n"
            "    if basis"
        ),
        (
            "        _check_regular(sigma[k], rank, singular_tol, None, p"
            "ositions[k], frame)\n"
            "    if basis"
        ),
        "tests/task/test_path_ik.py::test_singular_line_of_a_redundant_arm",
    ),
    (
        "task.ik.grid._track_redundant__mutmut_103",
        "toolkit/task/ik/grid.py",
        (
            "        _check_regular(sigma[k], rank, singular_tol, times[k"
            "], positions[k], frame)\n"
            "    if basis"
        ),
        (
            "        _check_regular(sigma[k], rank, singular_tol, times[k"
            "], positions[k], None)\n"
            "    if basis"
        ),
        "tests/task/test_path_ik.py::test_singular_line_of_a_redundant_arm",
    ),
    (
        "study.engine.batch_key__mutmut_4",
        "toolkit/study/engine.py",
        "reference_identity(trial.scenario, trial.plant),",
        "reference_identity(trial.scenario, None),",
        "tests/study/test_experiment_engine.py::test_batch_key_tells_plants_and_shared_gain_fields_apart",
    ),
    (
        "study.engine.batch_key__mutmut_6",
        "toolkit/study/engine.py",
        "reference_identity(trial.scenario, trial.plant),",
        "reference_identity(trial.scenario, ),",
        "tests/study/test_experiment_engine.py::test_batch_key_tells_plants_and_shared_gain_fields_apart",
    ),
    (
        "study.engine.batch_key__mutmut_8",
        "toolkit/study/engine.py",
        "canonical(_shared_fields(gains)),",
        "canonical(None),",
        "tests/study/test_experiment_engine.py::test_batch_key_tells_plants_and_shared_gain_fields_apart",
    ),
]


def main(names: list[str]) -> int:
    """Apply each selected mutant, run its test, restore; 1 if one is missed."""
    missed = 0
    for name, path, old, new, test in MUTANTS:
        if names and not any(n in name for n in names):
            continue
        assert open(path, encoding="utf-8").read().count(old) == 1, (name, old)
        found, last = caught(path, old, new, test)
        print(f"{name:<58} {'CAUGHT' if found else 'MISSED'}  ({last})")
        missed += not found
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
