"""The exact IK's batched pseudo-inverse from one SVD is numpy's pinv bit for bit."""

import numpy as np
import pytest

from toolkit.task.ik.grid import _pinv


@pytest.mark.parametrize("shape", [(50, 3, 2), (50, 3, 3), (50, 3, 6), (7, 6, 6)])
def test_pinv_from_the_svd_is_numpys(shape):
    """Random batches, one matrix made rank-deficient: equal to np.linalg.pinv."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=shape)
    a[0, :, -1] = a[0, :, 0]  # a rank-deficient member: its cut-off applies
    u, sigma, vt = np.linalg.svd(a, full_matrices=False)
    rcond = 1e-3 / sigma[:, 0]
    np.testing.assert_array_equal(_pinv(u, sigma, vt, rcond), np.linalg.pinv(a, rcond))
