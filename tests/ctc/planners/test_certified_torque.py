"""The certified torque scale against dense sampling of Drake's inverse dynamics on seeded
random trajectories, and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.trajectory import JointTrajectory
from ctc.errors import PlanningError
from ctc.planners.base import PlanStatus
from ctc.planners.certified_torque import certified_torque_scale
from ctc.topp.critical import torque_scale
from tests.helpers.trajectories import STILL_RAD, random_trajectory
from ur5e.model import UR5eModel


def _dense_torque(trajectory: JointTrajectory, model: UR5eModel, count: int = 20001,
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Torque and gravity torque (count, n) at ``count`` even instants [N m]."""
    t = np.linspace(trajectory.start_time_s, trajectory.end_time_s, count)
    q = trajectory.position(t)
    tau = model.inverse_dynamics_batch(q, trajectory.velocity(t), trajectory.acceleration(t))
    return tau, model.inverse_dynamics_batch(q, np.zeros_like(q), np.zeros_like(q))


@pytest.mark.parametrize("seed", range(3))
def test_scale_is_the_dense_critical_scale_and_keeps_every_sample(seed, ur5e_model_5kg):
    """Limits at 70-95% of each joint's peak |tau| (seeded): the certified scale keeps every
    dense sample inside the limits and is within 1e-5 of the dense critical scale."""
    model = ur5e_model_5kg
    trajectory = random_trajectory(seed + 20, scale=2.5)
    tau, gravity = _dense_torque(trajectory, model)
    rng = np.random.default_rng(seed)
    limits = np.maximum(np.abs(tau).max(axis=0) * rng.uniform(0.7, 0.95, 6),
                        np.abs(gravity).max(axis=0) * 1.2)
    dense_scale = float(torque_scale(tau, gravity, limits).max())
    found = certified_torque_scale(trajectory, model, limits, 1.0, "test")
    assert found.scale >= dense_scale * (1.0 - 1e-12)
    assert found.scale <= dense_scale * (1.0 + 1e-5)
    assert np.all(found.bound_Nm <= limits)
    scaled_tau, _ = _dense_torque(trajectory.time_scaled(found.scale), model)
    assert np.all(np.abs(scaled_tau) <= limits)


def test_a_proposed_scale_that_certifies_is_kept(ur5e_model_5kg):
    """Limits far above the peak: the proposed scale (0.5, a speed-up) is returned as it is,
    proven in one round."""
    trajectory = random_trajectory(1, scale=1.0)
    tau, _ = _dense_torque(trajectory, ur5e_model_5kg, 2001)
    limits = 10.0 * np.abs(tau).max(axis=0) / 0.5**2
    found = certified_torque_scale(trajectory, ur5e_model_5kg, limits, 0.5, "test")
    assert found.scale == 0.5 and found.rounds == 1


def test_gravity_above_a_limit_is_infeasible(ur5e_model_5kg):
    """A limit below the gravity torque at rest cannot be met by slowing: the planner's
    error says INFEASIBLE and names the joint."""
    coefficients = np.zeros((1, 6, 6))
    coefficients[0, 0] = STILL_RAD
    coefficients[0, 2] = 0.1  # a little acceleration, so the torque is not gravity alone
    trajectory = JointTrajectory(np.array([0.0, 1.0]), coefficients)
    gravity = np.abs(ur5e_model_5kg.gravity_torque(STILL_RAD))
    limits = np.full(6, 1e3)
    joint = int(np.argmax(gravity))
    limits[joint] = 0.5 * gravity[joint]
    with pytest.raises(PlanningError, match=f"joint {joint + 1}") as caught:
        certified_torque_scale(trajectory, ur5e_model_5kg, limits, 1.0, "test")
    assert caught.value.status is PlanStatus.INFEASIBLE
    assert caught.value.details["limit_Nm"] == limits[joint]
