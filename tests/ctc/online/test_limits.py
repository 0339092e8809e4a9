"""The limits in use: the compiled per-cycle update against its numpy reference."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import ConstraintSpec
from ctc.online.config import OnlineConfig
from ctc.online.ekf import LimitEstimate
from ctc.online.limits import LimitsInUse


@pytest.mark.parametrize("seed", (3, 11))
@pytest.mark.parametrize("as_estimate", (True, False))
def test_update_kernel_matches_reference(table2: ConstraintSpec, seed: int,
                                         as_estimate: bool) -> None:
    """Over seeded random planning limits (noise, drops past the drop threshold, slow
    drifts out of the band) the compiled update gives the reference's limits in use to
    1e-12 every cycle, and moves them (a test that cannot pass idle)."""
    rng = np.random.default_rng(seed)
    config = OnlineConfig()
    rated = np.array(table2.acceleration_max_rad_s2, dtype=float)
    compiled, reference = LimitsInUse(rated, config), LimitsInUse(rated, config)
    level = rated.copy()
    moves = 0
    for k in range(400):
        if k % 97 == 50:
            level = level * rng.uniform(0.6, 0.95, 6)  # a drop on some joints
        level = level * rng.uniform(0.998, 1.002, 6)
        mean = level + rng.normal(0.0, 0.05, 6)
        limits = LimitEstimate(mean, rng.uniform(0.0, 0.1, 6)) if as_estimate else mean
        before = compiled.acceleration_rad_s2
        got = compiled.update(limits)
        want = reference.update_reference(limits)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=0.0)
        moves += got is not before
    assert compiled.update(None) is compiled.acceleration_rad_s2
    assert moves >= 3, moves
