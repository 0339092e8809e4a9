"""Torque peaks the 2 kHz samples never see: motion inside one short segment, and a fourth
bump between samples behind three bumps that peak on samples."""

from __future__ import annotations

import numpy as np
import pytest

from ctc.core.spec import load_spec
from tests.helpers import dh_reference
from tests.helpers.check_context import context
from tests.helpers.trajectories import STILL_RAD, bump_amplitude, bump_trajectory
from verification.checks.torque import TorqueCheck

SHOULDER_LIFT = 1
GAP_WIDTH_S = 0.35e-3  # fits between two 2 kHz samples


def _independent_peak(trajectory, segment: int, joint: int, payload_kg: float) -> float:
    """Signed torque of largest magnitude on ``segment``, densely sampled, from the plain
    numpy DH model: M(q) qdd + dV/dq (the bumps' speeds are ~1e-2 rad/s, so the Coriolis
    terms are below 1e-3 N m)."""
    t = np.linspace(trajectory.breaks_s[segment], trajectory.breaks_s[segment + 1], 201)[1:-1]
    q, qdd = trajectory.position(t), trajectory.acceleration(t)
    tau = np.array([(dh_reference.mass_matrix(qk, payload_kg) @ ak
                     + dh_reference.potential_energy_gradient(qk, payload_kg))[joint]
                    for qk, ak in zip(q, qdd)])
    return float(tau[np.argmax(np.abs(tau))])


def test_motion_inside_one_short_segment_is_found(ur5e_model_5kg):
    """A move that lives only inside a 0.35 ms segment between two samples and reaches
    -281 N m on the shoulder lift (limit 150) fails, with its worst value and time."""
    spec = load_spec("payload5")
    start = 0.0101
    amplitude = bump_amplitude(ur5e_model_5kg, STILL_RAD, SHOULDER_LIFT, GAP_WIDTH_S, -281.0)
    traj = bump_trajectory(STILL_RAD, [(start, GAP_WIDTH_S, SHOULDER_LIFT, amplitude)], 0.02)
    truth = _independent_peak(traj, 1, SHOULDER_LIFT, spec.payload_kg)
    assert truth == pytest.approx(-281.0, abs=0.5)
    result = TorqueCheck().run(context(spec, trajectory=traj, model=ur5e_model_5kg))[
        SHOULDER_LIFT]
    assert not result.passed
    assert result.worst_value == pytest.approx(truth, abs=0.05)
    assert start < result.time_s < start + GAP_WIDTH_S


def test_a_fourth_bump_between_samples_is_found(ur5e_model_5kg):
    """Three bumps peaking on samples at -149 N m and a fourth between samples at -151 N m:
    the check fails on the fourth, at its peak."""
    spec = load_spec("payload5")
    on_sample = bump_amplitude(ur5e_model_5kg, STILL_RAD, SHOULDER_LIFT, 0.4e-3, -149.0)
    between = bump_amplitude(ur5e_model_5kg, STILL_RAD, SHOULDER_LIFT, GAP_WIDTH_S, -151.0)
    bumps = [(centre - 0.2e-3, 0.4e-3, SHOULDER_LIFT, on_sample)
             for centre in (0.005, 0.010, 0.015)]
    bumps.append((0.0201, GAP_WIDTH_S, SHOULDER_LIFT, between))
    traj = bump_trajectory(STILL_RAD, bumps, 0.03)
    peaks = [_independent_peak(traj, 2 * k + 1, SHOULDER_LIFT, spec.payload_kg)
             for k in range(4)]
    assert peaks[:3] == pytest.approx([-149.0] * 3, abs=0.05)
    assert peaks[3] == pytest.approx(-151.0, abs=0.05)
    result = TorqueCheck().run(context(spec, trajectory=traj, model=ur5e_model_5kg))[
        SHOULDER_LIFT]
    assert not result.passed
    assert result.worst_value == pytest.approx(peaks[3], abs=0.05)
    assert 0.0201 < result.time_s < 0.0201 + GAP_WIDTH_S
