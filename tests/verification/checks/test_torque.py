"""The torque check against direct inverse dynamics and dense sampling."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import ConstraintSpec, load_spec
from ctc.core.trajectory import JointTrajectory
from tests.helpers.check_context import context
from tests.helpers.trajectories import STILL_RAD, random_trajectory
from verification.checks.base import CheckMethod
from verification.checks.torque import TorqueCheck


@pytest.mark.parametrize("seed", range(3))
def test_torque_worst_matches_inverse_dynamics_and_dense_sampling(seed, model_cache):
    """The reported worst torque equals ur5e inverse_dynamics at the reported time, and no
    20 kHz sample exceeds it by more than 1e-6 relative."""
    traj = random_trajectory(seed, scale=3.0)
    spec = load_spec("payload5")
    model = model_cache.get(spec.payload_kg)
    results = TorqueCheck().run(context(spec, trajectory=traj, model=model))
    t = np.linspace(traj.start_time_s, traj.end_time_s, int(traj.duration_s * 20000) + 1)
    tau = model.inverse_dynamics_batch(traj.position(t), traj.velocity(t),
                                       traj.acceleration(t))
    for r in results:
        assert r.method is CheckMethod.CERTIFIED
        direct = model.inverse_dynamics(traj.position(r.time_s), traj.velocity(r.time_s),
                                        traj.acceleration(r.time_s))[r.joint]
        at_break = np.any(np.isclose(traj.breaks_s, r.time_s, atol=0.0, rtol=0.0))
        if not at_break:
            assert direct == pytest.approx(r.worst_value, rel=1e-9, abs=1e-9)
        dense_peak = np.abs(tau[:, r.joint]).max()
        assert abs(r.worst_value) >= dense_peak * (1 - 1e-6), f"seed {seed} joint {r.joint}"


def test_torque_uses_the_spec_payload(ur5e_model_5kg):
    """A 5 kg payload raises the shoulder-lift holding torque: the check sees the payload."""
    traj = JointTrajectory(np.array([0.0, 1.0]), np.zeros((1, 1, 6)) + STILL_RAD)
    light = ConstraintSpec(position_min_rad=-4, position_max_rad=4, velocity_max_rad_s=3,
                           acceleration_max_rad_s2=6, torque_max_Nm=[150] * 3 + [28] * 3)
    heavy = ConstraintSpec(position_min_rad=-4, position_max_rad=4, velocity_max_rad_s=3,
                           acceleration_max_rad_s2=6, torque_max_Nm=[150] * 3 + [28] * 3,
                           payload_kg=5.0)
    tau_light = TorqueCheck().run(context(light, trajectory=traj))[1].worst_value
    tau_heavy = TorqueCheck().run(context(heavy, trajectory=traj))[1].worst_value
    expected = ur5e_model_5kg.gravity_torque(STILL_RAD)[1]
    assert tau_heavy == pytest.approx(expected, rel=1e-9)
    assert abs(tau_heavy) > abs(tau_light) + 1.0
