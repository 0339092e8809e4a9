"""Constraint specifications: joint limits read from TOML, with built-in specs by name.

TOML keys (lists have one entry per joint; a single number applies to every joint):

``name``, ``description``, ``joint_names``, ``position_min``, ``position_max`` [rad],
``velocity_max`` [rad/s], ``acceleration_max`` [rad/s^2], ``jerk_max`` [rad/s^3, optional],
``torque_max`` [N m, optional], ``velocity_derating`` [1/s, optional: the seed's Eq. 9,
acceleration limit ``a_i,0 - k_i * ||qd||``], ``payload_kg`` [kg, at the flange], and a
``[tolerance]`` table (``position``, ``velocity``, ``acceleration``, ``jerk``, ``torque``,
``waypoint``): how far past a limit, in the limit's own unit, still counts as inside it;
``relative`` adds a fraction of each limit on top (see :class:`Tolerance`).
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from enum import Enum
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ctc.core.files import read_text_file
from ctc.errors import InputFileError, SpecError
from ur5e.parameters import EFFORT_LIMITS_NM, JOINT_NAMES

_TOLERANCE_KEYS = ("position", "velocity", "acceleration", "jerk", "torque", "waypoint",
                   "relative")
_VECTOR_KEYS = ("position_min", "position_max", "velocity_max", "acceleration_max",
                "jerk_max", "torque_max", "velocity_derating")
_TOP_KEYS = ("name", "description", "joint_names", "payload_kg", "tolerance", *_VECTOR_KEYS)


@dataclass(frozen=True)
class Tolerance:
    """How far past each limit still counts as inside it.

    The absolute fields are in the limit's own unit. ``relative`` is a fraction of each
    limit added on top (0: strict): a check of ``|x_i| <= L_i`` passes while
    ``|x_i| <= L_i + absolute + relative * L_i``, for velocity, acceleration (rated and the
    Eq. 9 derated limit, where the fraction is of the rated ``a_i,0``), jerk and torque; on
    the position range the fraction is of the range's width (a bound at 0 rad has no
    magnitude to scale). Rest, continuity and waypoints are not limits: only their absolute
    tolerance applies.
    """

    position_rad: float = 1e-9
    velocity_rad_s: float = 1e-9
    acceleration_rad_s2: float = 1e-9
    jerk_rad_s3: float = 1e-6
    torque_Nm: float = 1e-6
    waypoint_rad: float = 1e-6
    relative: float = 0.0

    def __post_init__(self) -> None:
        for f, key in zip(fields(self), _TOLERANCE_KEYS):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value < 0.0:
                raise SpecError(f"must be a finite number >= 0, got {value!r}",
                                key=f"tolerance.{key}", value=value)
            object.__setattr__(self, f.name, float(value))
        if self.relative >= 1.0:
            raise SpecError(f"must be a fraction of the limit in [0, 1), got {self.relative!r}",
                            key="tolerance.relative", value=self.relative)

    def slack(self, absolute: float, scale: float) -> float:
        """What may lie past a limit: ``absolute`` plus ``relative`` times ``|scale|`` (the
        limit itself, or the range's width for positions), in the limit's unit."""
        return float(absolute) + self.relative * abs(float(scale))

    @property
    def absolute(self) -> dict[str, float]:
        """The absolute tolerances by field name (``relative`` left out)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "relative"}


def _vector(key: str, value: ArrayLike | None, n: int, *, positive: bool,
            allow_zero: bool = False) -> np.ndarray:
    """A read-only (n,) vector from a number or a list; errors name the key and index."""
    if isinstance(value, (bool, str)) or value is None:
        raise SpecError(f"must be a number or a list of {n} numbers, got {value!r}", key=key,
                        value=value)
    raw = np.atleast_1d(np.asarray(value, dtype=object))
    if raw.ndim != 1:
        raise SpecError(f"must be a flat list of {n} numbers", key=key, value=value)
    if raw.size == 1 and np.ndim(value) == 0:
        raw = np.repeat(raw, n)
    if raw.size != n:
        raise SpecError(f"has {raw.size} entries, expected {n} (one per joint)", key=key,
                        value=value)
    out = np.empty(n)
    for i, item in enumerate(raw):
        if isinstance(item, bool) or not isinstance(item, (int, float, np.floating,
                                                            np.integer)):
            raise SpecError(f"is not a number: {item!r}", key=key, index=i, value=item)
        x = float(item)
        if not math.isfinite(x):
            raise SpecError(f"is {x} (must be finite)", key=key, index=i, value=x)
        if positive and (x < 0.0 or (x == 0.0 and not allow_zero)):
            bound = ">= 0" if allow_zero else "> 0"
            raise SpecError(f"must be {bound}, got {x}", key=key, index=i, value=x)
        out[i] = x
    out.flags.writeable = False
    return out


_DEFAULT_TOLERANCE = Tolerance()


def _joint_names(joint_names: Sequence[str]) -> tuple[str, ...]:
    names = tuple(joint_names)
    if not names or not all(isinstance(x, str) and x for x in names):
        raise SpecError("must be a non-empty list of non-empty strings", key="joint_names",
                        value=joint_names)
    if len(set(names)) != len(names):
        raise SpecError("has repeated names", key="joint_names", value=names)
    return names


def _position_range(position_min: ArrayLike, position_max: ArrayLike, n: int,
                    ) -> tuple[np.ndarray, np.ndarray]:
    lo = _vector("position_min", position_min, n, positive=False)
    hi = _vector("position_max", position_max, n, positive=False)
    bad = np.flatnonzero(lo >= hi)
    if bad.size:
        i = int(bad[0])
        raise SpecError(f"position_min {lo[i]} >= position_max {hi[i]}",
                        key="position_min", index=i, value=lo[i])
    return lo, hi


def _optional_vector(key: str, value: ArrayLike | None, n: int) -> np.ndarray | None:
    return None if value is None else _vector(key, value, n, positive=True)


def _payload(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value < 0.0:
        raise SpecError(f"must be a finite number >= 0, got {value!r}", key="payload_kg",
                        value=value)
    return float(value)


@dataclass(frozen=True, eq=False, init=False)
class ConstraintSpec:
    """Joint limits for n joints, validated when built; every vector is (n,).

    ``position_min_rad``/``position_max_rad`` [rad], ``velocity_max_rad_s`` [rad/s],
    ``acceleration_max_rad_s2`` [rad/s^2] (the rated a_i,0 of Eq. 9), optional
    ``jerk_max_rad_s3`` [rad/s^3] and ``torque_max_Nm`` [N m], ``velocity_derating_per_s``
    k_i [1/s] (zero when not given) and the flange payload ``payload_kg`` [kg].

    The constructor takes each vector as a number (the same for every joint) or n numbers;
    the attributes hold them as read-only float arrays (n,).
    """

    position_min_rad: np.ndarray
    position_max_rad: np.ndarray
    velocity_max_rad_s: np.ndarray
    acceleration_max_rad_s2: np.ndarray
    jerk_max_rad_s3: np.ndarray | None
    torque_max_Nm: np.ndarray | None
    velocity_derating_per_s: np.ndarray
    payload_kg: float
    tolerance: Tolerance
    joint_names: tuple[str, ...]
    name: str
    description: str

    def __init__(self, position_min_rad: ArrayLike, position_max_rad: ArrayLike,
                 velocity_max_rad_s: ArrayLike, acceleration_max_rad_s2: ArrayLike,
                 jerk_max_rad_s3: ArrayLike | None = None,
                 torque_max_Nm: ArrayLike | None = None,
                 velocity_derating_per_s: ArrayLike | None = None, payload_kg: float = 0.0,
                 tolerance: Tolerance = _DEFAULT_TOLERANCE,
                 joint_names: Sequence[str] = JOINT_NAMES, name: str = "custom",
                 description: str = "") -> None:
        names = _joint_names(joint_names)
        n = len(names)
        lo, hi = _position_range(position_min_rad, position_max_rad, n)
        derating = np.zeros(n) if velocity_derating_per_s is None else velocity_derating_per_s
        values: dict[str, object] = {
            "joint_names": names, "position_min_rad": lo, "position_max_rad": hi,
            "velocity_max_rad_s": _vector("velocity_max", velocity_max_rad_s, n, positive=True),
            "acceleration_max_rad_s2": _vector("acceleration_max", acceleration_max_rad_s2, n,
                                               positive=True),
            "jerk_max_rad_s3": _optional_vector("jerk_max", jerk_max_rad_s3, n),
            "torque_max_Nm": _optional_vector("torque_max", torque_max_Nm, n),
            "velocity_derating_per_s": _vector("velocity_derating", derating, n, positive=True,
                                               allow_zero=True),
            "payload_kg": _payload(payload_kg),
        }
        if not isinstance(tolerance, Tolerance):
            raise SpecError("must be a Tolerance", key="tolerance", value=tolerance)
        values.update(tolerance=tolerance, name=name, description=description)
        for key, value in values.items():
            object.__setattr__(self, key, value)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ConstraintSpec):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if a is None or b is None or not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    # typeshed declares object.__hash__ a method, so setting it to None (the documented
    # way to make instances unhashable) does not type-check.
    __hash__ = None  # type: ignore[assignment]

    # -- derived figures ---------------------------------------------------------------
    @property
    def num_joints(self) -> int:
        return len(self.joint_names)

    @property
    def has_derating(self) -> bool:
        return bool(np.any(self.velocity_derating_per_s > 0.0))

    def acceleration_limit(self, velocity_rad_s: np.ndarray) -> np.ndarray:
        """Eq. 9: ``a_i,0 - k_i * ||qd||`` [rad/s^2] for velocities (n,) or (K, n) [rad/s].

        May be <= 0 where the arm moves too fast to accelerate at all.
        """
        v = np.asarray(velocity_rad_s, dtype=float)
        speed = np.linalg.norm(v, axis=-1, keepdims=True)
        return self.acceleration_max_rad_s2 - self.velocity_derating_per_s * speed

    def __repr__(self) -> str:
        extras = []
        if self.jerk_max_rad_s3 is not None:
            extras.append("jerk")
        if self.torque_max_Nm is not None:
            extras.append("torque")
        if self.has_derating:
            extras.append("derating")
        return (f"ConstraintSpec(name={self.name!r}, joints={self.num_joints}, "
                f"vmax={self.velocity_max_rad_s.tolist()}, "
                f"amax={self.acceleration_max_rad_s2.tolist()}, payload_kg={self.payload_kg}"
                f"{', ' + '+'.join(extras) if extras else ''})")

    def with_overrides(self, *, payload_kg: float | None = None,
                       jerk_max_rad_s3: float | np.ndarray | None = None,
                       tolerance_rel: float | None = None) -> ConstraintSpec:
        """A copy with the payload, the jerk limit and/or the relative tolerance
        (:attr:`Tolerance.relative`) replaced (the CLI's overrides)."""
        if payload_kg is None and jerk_max_rad_s3 is None and tolerance_rel is None:
            return self
        jerk = self.jerk_max_rad_s3 if jerk_max_rad_s3 is None \
            else _vector("jerk_max", jerk_max_rad_s3, self.num_joints, positive=True)
        payload = self.payload_kg if payload_kg is None else payload_kg
        tolerance = self.tolerance if tolerance_rel is None \
            else replace(self.tolerance, relative=tolerance_rel)
        return replace(self, payload_kg=payload, jerk_max_rad_s3=jerk, tolerance=tolerance)

    # -- TOML -------------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The TOML form, readable back by :func:`spec_from_toml`."""
        def vec(x: np.ndarray) -> str:
            return "[" + ", ".join(repr(float(v)) for v in x) + "]"

        lines = [f"name = {_toml_str(self.name)}"]
        if self.description:
            lines.append(f"description = {_toml_str(self.description)}")
        lines.append("joint_names = [" + ", ".join(_toml_str(n) for n in self.joint_names)
                     + "]")
        lines += [
            f"position_min = {vec(self.position_min_rad)}",
            f"position_max = {vec(self.position_max_rad)}",
            f"velocity_max = {vec(self.velocity_max_rad_s)}",
            f"acceleration_max = {vec(self.acceleration_max_rad_s2)}",
        ]
        if self.jerk_max_rad_s3 is not None:
            lines.append(f"jerk_max = {vec(self.jerk_max_rad_s3)}")
        if self.torque_max_Nm is not None:
            lines.append(f"torque_max = {vec(self.torque_max_Nm)}")
        lines.append(f"velocity_derating = {vec(self.velocity_derating_per_s)}")
        lines.append(f"payload_kg = {self.payload_kg!r}")
        lines.append("")
        lines.append("[tolerance]")
        for f, key in zip(fields(self.tolerance), _TOLERANCE_KEYS):
            lines.append(f"{key} = {getattr(self.tolerance, f.name)!r}")
        return "\n".join(lines) + "\n"


def _toml_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def spec_from_mapping(data: dict, default_name: str = "custom") -> ConstraintSpec:
    """Build a spec from parsed TOML; unknown keys and missing required keys are errors."""
    for key in data:
        if key not in _TOP_KEYS:
            raise SpecError(f"unknown key (known: {', '.join(_TOP_KEYS)})", key=key)
    for key in ("position_min", "position_max", "velocity_max", "acceleration_max"):
        if key not in data:
            raise SpecError("is required", key=key)
    tolerance_table = data.get("tolerance", {})
    if not isinstance(tolerance_table, dict):
        raise SpecError("must be a table", key="tolerance", value=tolerance_table)
    for key in tolerance_table:
        if key not in _TOLERANCE_KEYS:
            raise SpecError(f"unknown key (known: {', '.join(_TOLERANCE_KEYS)})",
                            key=f"tolerance.{key}")
    tolerance = Tolerance(**{f.name: tolerance_table[key]
                             for f, key in zip(fields(Tolerance), _TOLERANCE_KEYS)
                             if key in tolerance_table})
    names = data.get("joint_names")
    if names is None:
        n = _infer_joint_count(data)
        names = JOINT_NAMES if n == len(JOINT_NAMES) else tuple(f"joint_{i + 1}"
                                                                 for i in range(n))
    if not isinstance(names, (list, tuple)):
        raise SpecError("must be a list of strings", key="joint_names", value=names)
    for text_key in ("name", "description"):
        if text_key in data and not isinstance(data[text_key], str):
            raise SpecError("must be a string", key=text_key, value=data[text_key])
    return ConstraintSpec(
        position_min_rad=data["position_min"],
        position_max_rad=data["position_max"],
        velocity_max_rad_s=data["velocity_max"],
        acceleration_max_rad_s2=data["acceleration_max"],
        jerk_max_rad_s3=data.get("jerk_max"),
        torque_max_Nm=data.get("torque_max"),
        velocity_derating_per_s=data.get("velocity_derating"),
        payload_kg=data.get("payload_kg", 0.0),
        tolerance=tolerance,
        joint_names=tuple(names),
        name=data.get("name", default_name),
        description=data.get("description", ""),
    )


def _infer_joint_count(data: dict) -> int:
    for key in _VECTOR_KEYS:
        value = data.get(key)
        if isinstance(value, list):
            return len(value)
    return len(JOINT_NAMES)


def spec_from_toml(text: str, source: str = "<toml>") -> ConstraintSpec:
    """Parse TOML text; syntax errors become :class:`InputFileError` naming the line, an
    integer beyond every float names its key."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(f"invalid TOML: {exc}", path=source) from exc
    except ValueError as exc:  # an integer past Python's digit limit for int()
        row, key = _longest_number_line(text)
        raise InputFileError(f"a number too long to read ({' '.join(str(exc).split()[:8])})",
                             path=source, row=row, column=key) from None
    _refuse_huge_integers(data, source, "")
    return spec_from_mapping(data, default_name=Path(source).stem)


def _longest_number_line(text: str) -> tuple[int, str | None]:
    """The row and key of the line holding the longest run of digits."""
    lines = text.splitlines() or [""]
    row = max(range(len(lines)), key=lambda i: max((len(m) for m in re.findall(r"\d+",
                                                                              lines[i])),
                                                   default=0))
    key = lines[row].split("=", 1)[0].strip() if "=" in lines[row] else None
    return row + 1, key


def _refuse_huge_integers(value: object, source: str, key: str) -> None:
    """Every integer in parsed TOML must fit a float (|x| < 2**1024)."""
    if isinstance(value, dict):
        for k, v in value.items():
            _refuse_huge_integers(v, source, f"{key}.{k}" if key else str(k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _refuse_huge_integers(v, source, f"{key}[{i}]")
    elif isinstance(value, int) and not isinstance(value, bool) and abs(value) >= _FLOAT_CAP:
        raise InputFileError(f"an integer of {len(str(abs(value)))} digits, beyond every "
                             f"float", path=source, column=key)


_FLOAT_CAP = 2**1024


class BuiltinSpec(Enum):
    """The specs shipped with the toolkit, by the name the CLI accepts."""

    TABLE2 = "table2"
    TABLE2_DERATED = "table2-derated"
    PAYLOAD5 = "payload5"


# Table 2's speed limit at full derating: k = 0.2 /s takes 17% off the 6.28 rad/s^2 rating at
# the ~5.5 rad/s joint-speed norm Table 1 reaches at top speed, so Eq. 9 binds mid-motion
# while the arm can still accelerate hard from rest.
TABLE2_DERATING_PER_S = 0.2


# Table 1 gives its waypoints to 4 decimals, so its last one (1.5708, 1.0472, ..) lies up to
# 3.7e-6 rad outside Table 2's exact ranges (pi/2, pi/3, ..). Half a unit of that 4th decimal
# is the position tolerance the seed's own numbers need.
TABLE2_POSITION_TOLERANCE_RAD = 5e-5


def _table2(*, velocity_derating_per_s: float | None = None, name: str = "table2",
            description: str = "The seed's Table 2 with the UR5e effort limits as torque "
                               "limits.") -> ConstraintSpec:
    return ConstraintSpec(
        position_min_rad=[-math.pi / 2, -math.pi / 3, -math.pi / 2, -math.pi, -math.pi / 4,
                          -math.pi / 6],
        position_max_rad=[math.pi / 2, math.pi / 3, 0.0, 0.0, math.pi / 4, math.pi / 6],
        velocity_max_rad_s=3.14,
        acceleration_max_rad_s2=6.28,
        torque_max_Nm=EFFORT_LIMITS_NM.tolist(),
        velocity_derating_per_s=velocity_derating_per_s,
        tolerance=Tolerance(position_rad=TABLE2_POSITION_TOLERANCE_RAD),
        name=name,
        description=description,
    )


def builtin_spec(which: BuiltinSpec | str) -> ConstraintSpec:
    """A built-in spec by enum member or name (``table2``, ``table2-derated``, ``payload5``)."""
    try:
        kind = which if isinstance(which, BuiltinSpec) else BuiltinSpec(which)
    except ValueError:
        known = ", ".join(b.value for b in BuiltinSpec)
        raise SpecError(f"unknown built-in spec {which!r} (known: {known})", key="name",
                        value=which) from None
    if kind is BuiltinSpec.TABLE2:
        return _table2()
    if kind is BuiltinSpec.TABLE2_DERATED:
        return _table2(
            velocity_derating_per_s=TABLE2_DERATING_PER_S,
            name="table2-derated",
            description="Table 2 with a velocity derating k = 0.2 /s (Eq. 9), which binds "
                        "at the top speed of Table 1.",
        )
    return ConstraintSpec(
        position_min_rad=-2.0 * math.pi,
        position_max_rad=2.0 * math.pi,
        velocity_max_rad_s=3.14,
        acceleration_max_rad_s2=40.0,
        torque_max_Nm=EFFORT_LIMITS_NM.tolist(),
        payload_kg=5.0,
        name="payload5",
        description="UR5e hardware limits (+-360 deg, 3.14 rad/s), acceleration raised to "
                    "40 rad/s^2, 5 kg at the flange: the effort limits bind.",
    )


def load_spec(name_or_path: str | Path) -> ConstraintSpec:
    """A built-in spec by name, or a TOML file by path."""
    text = str(name_or_path)
    if text in {b.value for b in BuiltinSpec}:
        return builtin_spec(text)
    path = Path(text)
    if path.suffix.lower() != ".toml" and not path.exists():
        known = ", ".join(b.value for b in BuiltinSpec)
        raise InputFileError(f"not a built-in spec ({known}) nor a .toml file", path=text)
    return spec_from_toml(read_text_file(path), text)
