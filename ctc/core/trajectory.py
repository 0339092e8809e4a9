"""The one joint trajectory type: planners return it, verification and reports consume it.

A :class:`JointTrajectory` is a piecewise polynomial in time [s], exact at every instant:
q (N, n) [rad], qd [rad/s], qdd [rad/s^2] and jerk [rad/s^3] come from the polynomial
itself, never from sampling. It is written to JSON exactly (breaks and coefficients) and to
CSV as samples at a rate (header ``t,q1..qn,qd1..qdn,qdd1..qddn``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ctc.core import polynomial
from ctc.core.files import parse_json_text, read_text_file, to_jsonable, write_text_atomic
from ctc.core.samples import MAX_MAGNITUDE, TrajectorySamples
from ctc.errors import InputFileError, TrajectoryError

JSON_FORMAT = "ctc.joint_trajectory"
JSON_VERSION = 1
# The most samples a trajectory is written as (a 1e8-row CSV is about 20 GB): more is a
# rate or a duration beyond what any controller or file can use.
MAX_SAMPLES = 100_000_000
DOMAIN_EPS_S = 1e-9


def default_joint_names(n: int) -> tuple[str, ...]:
    """``q1 .. qn``: the names used in CSV headers and when none are given."""
    return tuple(f"q{i + 1}" for i in range(n))


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """Piecewise polynomial joint trajectory.

    ``breaks_s`` (M+1,) [s], strictly increasing; ``coefficients`` (M, K+1, n): on segment
    j, joint i follows ``sum_k coefficients[j, k, i] * (t - breaks_s[j])**k`` [rad].
    """

    breaks_s: np.ndarray
    coefficients: np.ndarray
    joint_names: tuple[str, ...] = ()
    metadata: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        breaks = polynomial.validate_breaks(self.breaks_s)
        coefficients = polynomial.validate_coefficients(self.coefficients, breaks.size - 1)
        n = coefficients.shape[2]
        names = tuple(self.joint_names) if self.joint_names else default_joint_names(n)
        if len(names) != n:
            raise TrajectoryError(
                f"{len(names)} joint names for {n} joints: {names!r}", value=names)
        object.__setattr__(self, "breaks_s", breaks)
        object.__setattr__(self, "coefficients", coefficients)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    # -- shape and domain -------------------------------------------------------------
    @property
    def num_joints(self) -> int:
        return int(self.coefficients.shape[2])

    @property
    def num_segments(self) -> int:
        return int(self.coefficients.shape[0])

    @property
    def degree(self) -> int:
        return int(self.coefficients.shape[1] - 1)

    @property
    def start_time_s(self) -> float:
        return float(self.breaks_s[0])

    @property
    def end_time_s(self) -> float:
        return float(self.breaks_s[-1])

    @property
    def duration_s(self) -> float:
        return self.end_time_s - self.start_time_s

    def __repr__(self) -> str:
        planner = self.metadata.get("planner")
        origin = f", planner={planner!r}" if planner else ""
        return (f"JointTrajectory(duration_s={self.duration_s:.6f}, joints={self.num_joints}, "
                f"segments={self.num_segments}, degree={self.degree}{origin})")

    # -- evaluation ---------------------------------------------------------------------
    def _times(self, t: object) -> tuple[np.ndarray, bool]:
        arr = np.asarray(t, dtype=float)
        scalar = arr.ndim == 0
        flat = arr.reshape(-1)
        lo, hi = self.start_time_s - DOMAIN_EPS_S, self.end_time_s + DOMAIN_EPS_S
        if flat.size and (not np.all(np.isfinite(flat)) or flat.min() < lo or flat.max() > hi):
            bad = flat[~np.isfinite(flat) | (flat < lo) | (flat > hi)][0]
            raise TrajectoryError(
                f"time {bad!r} s outside the trajectory [{self.start_time_s}, "
                f"{self.end_time_s}] s", value=float(bad))
        return np.clip(flat, self.start_time_s, self.end_time_s), scalar

    def evaluate(self, t: object, derivative: int = 0) -> np.ndarray:
        """The ``derivative``-th time derivative at t: (n,) for a scalar, (K, n) for (K,)."""
        if derivative < 0:
            raise TrajectoryError(f"derivative order must be >= 0, got {derivative}",
                                  value=derivative)
        times, scalar = self._times(t)
        values = polynomial.evaluate(self.breaks_s, self.derivative_coefficients(derivative),
                                     times, 0)
        return values[0] if scalar else values

    def position(self, t: object) -> np.ndarray:
        """q(t) [rad]."""
        return self.evaluate(t, 0)

    def velocity(self, t: object) -> np.ndarray:
        """qd(t) [rad/s]."""
        return self.evaluate(t, 1)

    def acceleration(self, t: object) -> np.ndarray:
        """qdd(t) [rad/s^2]."""
        return self.evaluate(t, 2)

    def jerk(self, t: object) -> np.ndarray:
        """Third derivative [rad/s^3] (one-sided from the right at breaks)."""
        return self.evaluate(t, 3)

    def derivative_coefficients(self, order: int) -> np.ndarray:
        """(M, K+1-order, n) coefficients of the ``order``-th derivative, per segment.

        Computed once per order and kept (the trajectory is immutable); order k is one
        differentiation of order k-1, the same steps (and bits) as
        :func:`ctc.core.polynomial.derivative_coefficients` takes from the start.
        """
        cache = self.__dict__.setdefault("_derivative_cache", {})
        if order not in cache:
            if order == 0:
                c = self.coefficients
            elif self.coefficients.shape[1] <= order:
                c = polynomial.derivative_coefficients(self.coefficients, order)
            else:
                c = polynomial.derivative_coefficients(self.derivative_coefficients(order - 1))
            c.flags.writeable = False
            cache[order] = c
        return cache[order]

    def segment_values(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Left and right end values (M, n) of the ``order``-th derivative of each segment."""
        c = self.derivative_coefficients(order)
        h = np.diff(self.breaks_s)
        left = c[:, 0, :].copy()
        right = c[:, -1, :].copy()
        for k in range(c.shape[1] - 2, -1, -1):
            right = right * h[:, None] + c[:, k, :]
        return left, right

    # -- transformation ------------------------------------------------------------------
    def sample_times(self, rate_hz: float) -> np.ndarray:
        """Sample instants at ``rate_hz`` from the start, always including the last instant."""
        if not math.isfinite(rate_hz) or rate_hz <= 0.0:
            raise TrajectoryError(f"sample rate must be > 0 Hz, got {rate_hz!r}",
                                  value=rate_hz)
        dt = 1.0 / rate_hz
        count = math.floor(self.duration_s / dt + 1e-9)
        if count + 1 > MAX_SAMPLES:
            raise TrajectoryError(
                f"sampling {self.duration_s:g} s at {rate_hz:g} Hz gives {count + 1:.3g} "
                f"samples, more than {MAX_SAMPLES:.0e}: lower the rate", value=rate_hz)
        times = self.start_time_s + dt * np.arange(count + 1)
        if self.end_time_s - times[-1] > 1e-9:
            times = np.append(times, self.end_time_s)
        else:
            times[-1] = self.end_time_s
        return times

    def sample(self, rate_hz: float) -> TrajectorySamples:
        """Samples (t, q, qd, qdd) at ``rate_hz``, including the last instant."""
        times = self.sample_times(rate_hz)
        return TrajectorySamples(
            time_s=times,
            position_rad=self.position(times),
            velocity_rad_s=self.velocity(times),
            acceleration_rad_s2=self.acceleration(times),
            joint_names=self.joint_names,
            derivative_sources={"velocity": "exact", "acceleration": "exact"},
        )

    def time_scaled(self, factor: float) -> JointTrajectory:
        """The same motion played ``factor`` times slower (t -> factor * t from the start).

        ``factor < 1`` plays it faster: velocities scale by 1/factor, accelerations by
        1/factor^2.
        """
        if not math.isfinite(factor) or factor <= 0.0:
            raise TrajectoryError(f"time scale factor must be > 0, got {factor!r}",
                                  value=factor)
        powers = np.arange(self.coefficients.shape[1], dtype=float)
        coefficients = self.coefficients / factor ** powers[None, :, None]
        breaks = self.start_time_s + factor * (self.breaks_s - self.start_time_s)
        return JointTrajectory(breaks, coefficients, self.joint_names,
                               {**self.metadata, "time_scale_factor": factor})

    def with_metadata(self, **entries: object) -> JointTrajectory:
        """A copy with ``entries`` added to the metadata."""
        return JointTrajectory(self.breaks_s, self.coefficients, self.joint_names,
                               {**self.metadata, **entries})

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_quintic_hermite(cls, times_s: np.ndarray, position_rad: np.ndarray,
                             velocity_rad_s: np.ndarray, acceleration_rad_s2: np.ndarray,
                             joint_names: tuple[str, ...] = (),
                             metadata: Mapping[str, object] | None = None) -> JointTrajectory:
        """Quintic segments through knots (K,) [s] with q, qd, qdd (K, n) at each knot.

        The result is C2: position, velocity and acceleration are continuous.
        """
        t = polynomial.validate_breaks(times_s)
        q, v, a = (np.asarray(x, dtype=float) for x in
                   (position_rad, velocity_rad_s, acceleration_rad_s2))
        c = polynomial.quintic_hermite(np.diff(t), q[:-1], v[:-1], a[:-1], q[1:], v[1:], a[1:])
        return cls(t, c, joint_names, metadata or {})

    @classmethod
    def from_cubic_hermite(cls, times_s: np.ndarray, position_rad: np.ndarray,
                           velocity_rad_s: np.ndarray, joint_names: tuple[str, ...] = (),
                           metadata: Mapping[str, object] | None = None) -> JointTrajectory:
        """Cubic segments through knots (K,) [s] with q, qd (K, n): C1, qdd may jump."""
        t = polynomial.validate_breaks(times_s)
        q, v = np.asarray(position_rad, dtype=float), np.asarray(velocity_rad_s, dtype=float)
        c = polynomial.cubic_hermite(np.diff(t), q[:-1], v[:-1], q[1:], v[1:])
        return cls(t, c, joint_names, metadata or {})

    # -- files -----------------------------------------------------------------------------
    def to_json_dict(self) -> dict:
        """The exact JSON form: breaks, per-segment per-joint ascending coefficients."""
        return {
            "format": JSON_FORMAT,
            "version": JSON_VERSION,
            "joint_names": list(self.joint_names),
            "units": {"time": "s", "position": "rad"},
            "basis": "q[joint](t) = sum_k coefficients[segment][joint][k] * "
                     "(t - breaks_s[segment])**k",
            "breaks_s": self.breaks_s.tolist(),
            "coefficients": np.transpose(self.coefficients, (0, 2, 1)).tolist(),
            "metadata": to_jsonable(dict(self.metadata)),
        }

    @classmethod
    def from_json_dict(cls, data: object, source: str = "<json>") -> JointTrajectory:
        """Read the form written by :meth:`to_json_dict`; errors name the file and key."""
        if not isinstance(data, Mapping):
            raise InputFileError("top level must be a JSON object", path=source)
        if data.get("format") != JSON_FORMAT:
            raise InputFileError(
                f"'format' must be {JSON_FORMAT!r}, got {_shown(data.get('format'))}",
                path=source)
        for key in ("breaks_s", "coefficients"):
            if key not in data:
                raise InputFileError(f"missing key {key!r}", path=source)
        try:
            breaks = np.array(data["breaks_s"], dtype=float)
            coefficients = np.transpose(np.array(data["coefficients"], dtype=float), (0, 2, 1))
        except (TypeError, ValueError, OverflowError) as exc:
            raise InputFileError(f"breaks_s/coefficients are not numeric arrays ({exc})",
                                 path=source) from exc
        names = data.get("joint_names", [])
        if not isinstance(names, (list, tuple)) or not all(isinstance(x, str) for x in names):
            raise InputFileError(f"'joint_names' must be a list of strings, got "
                                 f"{_shown(names)}", path=source, column="joint_names")
        metadata = data.get("metadata", {})
        if metadata is not None and not isinstance(metadata, Mapping):
            raise InputFileError(f"'metadata' must be an object, got {_shown(metadata)}",
                                 path=source, column="metadata")
        try:
            trajectory = cls(breaks, coefficients, tuple(names), metadata or {})
        except TrajectoryError as exc:
            raise InputFileError(str(exc), path=source) from exc
        _check_evaluable(trajectory, source)
        return trajectory

    def save_json(self, path: str | Path) -> None:
        """Write the exact JSON form (whole or not at all)."""
        write_text_atomic(path, json.dumps(self.to_json_dict(), indent=1) + "\n")

    @classmethod
    def load_json(cls, path: str | Path) -> JointTrajectory:
        """Read a trajectory JSON file (``-``: standard input)."""
        return cls.from_json_text(read_text_file(path), str(path))

    @classmethod
    def from_json_text(cls, text: str, source: str = "<json>") -> JointTrajectory:
        """:meth:`load_json` on text already read (``source`` names it in errors)."""
        if not text.strip():
            raise InputFileError("file is empty", path=source)
        return cls.from_json_dict(parse_json_text(text, source), source)

    def save_csv(self, path: str | Path, rate_hz: float = 500.0) -> None:
        """Write samples at ``rate_hz`` (including the last instant) to CSV."""
        self.sample(rate_hz).save_csv(path)

    def save(self, path: str | Path, rate_hz: float = 500.0) -> None:
        """Write by extension: ``.json`` exact, ``.csv`` samples at ``rate_hz``."""
        suffix = Path(path).suffix.lower()
        if suffix == ".json":
            self.save_json(path)
        elif suffix == ".csv":
            self.save_csv(path, rate_hz)
        else:
            raise InputFileError("output must end in .json or .csv", path=str(path))


def _check_evaluable(trajectory: JointTrajectory, source: str) -> None:
    """Every value up to jerk bounded by :data:`MAX_MAGNITUDE` on every segment.

    ``sum_k k!/(k-r)! |c_k| h^(k-r)`` bounds the r-th derivative over a segment of length
    h; beyond the bound (or not finite) the file asks for values too large to evaluate
    (the dynamics would overflow), named by segment and joint.
    """
    c = np.abs(trajectory.coefficients)  # (segments, degree + 1, joints)
    h = np.diff(trajectory.breaks_s)[:, None, None]
    k = np.arange(c.shape[1], dtype=float)[None, :, None]
    for order in range(min(4, c.shape[1])):
        falling = np.prod([np.maximum(k - j, 0.0) for j in range(order)], axis=0) \
            if order else np.ones_like(k)
        with np.errstate(over="ignore", invalid="ignore"):
            bound = np.sum(falling * c * h ** np.maximum(k - order, 0.0), axis=1)
        bad = ~(bound <= MAX_MAGNITUDE)
        if np.any(bad):
            seg, joint = (int(x[0]) for x in np.nonzero(bad))
            raise InputFileError(
                f"segment {seg}, joint {joint + 1}: derivative {order} reaches "
                f"{float(bound[seg, joint]):.3g}, beyond {MAX_MAGNITUDE:g} (too large to "
                f"evaluate)", path=source, column="coefficients")


def _shown(value: object, limit: int = 40) -> str:
    """A short repr for a message (a huge value stays a line)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def concatenate(parts: list[JointTrajectory]) -> JointTrajectory:
    """Play trajectories one after another (each shifted to start where the last ended).

    The caller makes sure the states match at the joins (e.g. every part ends at rest).
    """
    if len(parts) == 1:
        return parts[0]
    degree = max(p.degree for p in parts)
    breaks = [parts[0].breaks_s - parts[0].start_time_s]
    coefficients = []
    offset = parts[0].duration_s
    for i, part in enumerate(parts):
        c = part.coefficients
        if c.shape[1] < degree + 1:
            c = np.concatenate([c, np.zeros((c.shape[0], degree + 1 - c.shape[1],
                                             c.shape[2]))], axis=1)
        coefficients.append(c)
        if i:
            breaks.append(offset + (part.breaks_s[1:] - part.start_time_s))
            offset += part.duration_s
    return JointTrajectory(np.concatenate(breaks), np.concatenate(coefficients),
                           parts[0].joint_names, dict(parts[0].metadata))
