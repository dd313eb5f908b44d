"""Joint limits of an arm: position, velocity, acceleration and jerk, per joint.

The MJCF convention (documented in docs/your-arm.md and in ``models/arm7.xml``): position limits
are the joints' ``range``; the derivative limits are three ``<custom><numeric>`` fields of the arm
file, each with one value per hinge/slide joint *in the order the joints appear in the file*::

    <custom>
      <numeric name="mjcost_velocity_limit"     data="2.175 2.175 ..."/>  <!-- [rad/s]   -->
      <numeric name="mjcost_acceleration_limit" data="15 7.5 ..."/>       <!-- [rad/s^2] -->
      <numeric name="mjcost_jerk_limit"         data="7500 3750 ..."/>    <!-- [rad/s^3] -->
    </custom>

A field that is missing means "unlimited" (``inf``) for that derivative. A task file's
``[robot]`` section (``velocity_limit``, ``acceleration_limit``, ``jerk_limit``) and the
command line (``--velocity-limit`` ...) override them with one value for every joint or one
per joint (:meth:`JointLimits.override`).

API (small on purpose, other modules import it): :class:`JointLimits`,
:func:`read_joint_limits` (from an ``MjModel``), :func:`arm_joint_limits` (from an
:class:`mjcost.sim.arm_config.ArmConfig`), :data:`NUMERIC_FIELDS`.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError, ModelError

__all__ = [
    "DERIVATIVES",
    "NUMERIC_FIELDS",
    "JointLimits",
    "read_joint_limits",
    "arm_joint_limits",
    "limit_ratios",
    "sampling_bounds",
    "unwrap_towards",
    "LIMIT_SOURCES",
]

#: Where a derivative limit came from (``JointLimits.sources``).
LIMIT_SOURCES = ("model", "default", "model+default", "task file", "command line")

#: The limited derivatives, in order.
DERIVATIVES = ("velocity", "acceleration", "jerk")
#: Derivative -> name of the MJCF ``<numeric>`` field that holds its per-joint limits.
NUMERIC_FIELDS = {d: f"mjcost_{d}_limit" for d in DERIVATIVES}

_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


@dataclasses.dataclass(frozen=True, eq=False)
class JointLimits:
    """Per-joint limits of an arm (arrays follow ``names``).

    Attributes:
        names: (n,) joint names.
        lower, upper: (n,) [rad or m] position limits (``-inf``/``inf`` where unlimited).
        velocity: (n,) [rad/s] speed limits (``inf``: unlimited).
        acceleration: (n,) [rad/s²].
        jerk: (n,) [rad/s³].
        sources: Derivative -> where its limits came from (:data:`LIMIT_SOURCES`); a
            derivative not listed is the model's.
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    sources: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        n = len(self.names)
        object.__setattr__(self, "names", tuple(self.names))
        for f in ("lower", "upper", *DERIVATIVES):
            a = np.array(getattr(self, f), dtype=float)
            if a.shape != (n,) or np.any(np.isnan(a)):
                raise InvalidParameterError(f"JointLimits.{f} must be {n} numbers, got {a}")
            if f in DERIVATIVES and np.any(a <= 0):
                raise InvalidParameterError(f"{f} limits must be > 0, got {a.tolist()}")
            a.setflags(write=False)
            object.__setattr__(self, f, a)
        if np.any(self.lower > self.upper):
            raise InvalidParameterError("JointLimits: a lower position limit exceeds its upper")

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.names)

    def source(self, derivative: str) -> str:
        """Where ``derivative``'s limits came from (:data:`LIMIT_SOURCES`)."""
        return dict(self.sources).get(derivative, "model")

    def override(
        self, *, source: str = "command line", **values: float | Sequence[float] | None
    ) -> JointLimits:
        """A copy with some derivative limits replaced (``velocity=2.0`` or one per joint);
        ``source`` names who gave them (``"command line"`` or ``"task file"``).

        Raises:
            InvalidParameterError: An unknown derivative, a wrong count, or a value that is not
                finite and > 0; the message names the parameter.
        """
        kw: dict[str, np.ndarray] = {}
        for name, value in values.items():
            if name not in DERIVATIVES:
                raise InvalidParameterError(
                    f"unknown limit {name!r}; valid choices: {', '.join(DERIVATIVES)}"
                )
            if value is None:
                continue
            a = np.atleast_1d(np.asarray(value, dtype=float))
            if a.size == 1:
                a = np.full(self.n, float(a[0]))
            if a.shape != (self.n,):
                raise InvalidParameterError(
                    f"{name}_limit needs 1 value or {self.n} (one per joint), got {a.size}"
                )
            if not np.all(np.isfinite(a) & (a > 0)):
                raise InvalidParameterError(
                    f"{name}_limit must be finite and > 0, got {a.tolist()}"
                )
            kw[name] = a
        sources = dict(self.sources) | {name: source for name in kw}
        return dataclasses.replace(
            self,
            sources=tuple(sources.items()),
            **kw,  # type: ignore[arg-type]  # mypy reads **kw as names=
        )

    def summary(self) -> dict[str, object]:
        """JSON-ready fields (``None`` for unlimited)."""

        def clean(a: np.ndarray) -> list[float | None]:
            return [float(v) if np.isfinite(v) else None for v in a]

        return {
            "joints": list(self.names),
            **{f: clean(getattr(self, f)) for f in ("lower", "upper", *DERIVATIVES)},
            "continuous": [
                bool(not (np.isfinite(a) and np.isfinite(b)))
                for a, b in zip(self.lower, self.upper, strict=True)
            ],
            "limits_source": {
                "position": "model",
                **{d: self.source(d) for d in DERIVATIVES},
            },
        }


def read_joint_limits(
    model: mujoco.MjModel, joints: Sequence[str], *, where: str = "the model"
) -> JointLimits:
    """The limits of ``joints`` in ``model`` by the convention of this module.

    Args:
        model: A compiled arm model (the arm's own file, not a composed scene: the numeric
            fields index the file's hinge/slide joints).
        joints: Names of the arm joints, in planning order.
        where: Named in error messages (e.g. the file).

    Raises:
        ModelError: A numeric field has the wrong length, or a value <= 0.
        InvalidParameterError: A joint does not exist.
    """
    order = [j for j in range(model.njnt) if int(model.jnt_type[j]) in _ONE_DOF]
    ids = []
    for name in joints:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0 or j not in order:
            raise InvalidParameterError(f"joint {name!r} is not a hinge or slide joint of {where}")
        ids.append(j)
    limited = model.jnt_limited[ids].astype(bool)
    lower = np.where(limited, model.jnt_range[ids, 0], -np.inf)
    upper = np.where(limited, model.jnt_range[ids, 1], np.inf)
    out = {}
    for deriv, field in NUMERIC_FIELDS.items():
        k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, field)
        if k < 0:
            out[deriv] = np.full(len(ids), np.inf)
            continue
        adr, size = int(model.numeric_adr[k]), int(model.numeric_size[k])
        data = np.asarray(model.numeric_data[adr : adr + size], dtype=float)
        if size != len(order):
            raise ModelError(
                f"{where}: <numeric name={field!r}> has {size} values; it needs one per "
                f"hinge/slide joint in file order ({len(order)})"
            )
        if not np.all(np.isfinite(data) & (data > 0)):
            raise ModelError(f"{where}: <numeric name={field!r}> values must be > 0, got {data}")
        out[deriv] = data[[order.index(j) for j in ids]]
    return JointLimits(tuple(joints), lower, upper, **out)  # type: ignore[arg-type]


@functools.lru_cache(maxsize=16)
def _cached(path: str, mtime: float, joints: tuple[str, ...]) -> JointLimits:
    try:
        model = mujoco.MjModel.from_xml_path(path)
    except Exception as exc:  # mujoco raises ValueError with the XML error text
        raise ModelError(f"cannot load arm model {path}: {exc}") from exc
    from mjcost.sim.arm_model import default_limits

    read = read_joint_limits(model, joints, where=path)
    given = {d: getattr(read, d) for d in DERIVATIVES}
    filled, sources = default_limits(model, joints, given)
    return dataclasses.replace(read, sources=tuple(sources.items()), **filled)  # type: ignore[arg-type]


def arm_joint_limits(arm: object) -> JointLimits:
    """The limits of an :class:`mjcost.sim.arm_config.ArmConfig` (its file and joints), cached;
    derivative limits the file does not give are filled by
    :func:`mjcost.sim.arm_model.default_limits` (``sources`` says which)."""
    path = Path(arm.path)  # type: ignore[attr-defined]
    joints = tuple(arm.joints)  # type: ignore[attr-defined]
    return _cached(str(path), path.stat().st_mtime, joints)


def limit_ratios(
    limits: JointLimits,
    velocity: npt.ArrayLike,
    acceleration: npt.ArrayLike,
    jerk: npt.ArrayLike | None = None,
) -> dict[str, float]:
    """Largest |derivative| / limit over samples (T, n) and joints, per derivative (0 if none)."""
    out = {}
    for name, values in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
        if values is None:
            continue
        v = np.abs(np.asarray(values, dtype=float))
        if v.size == 0:
            out[name] = 0.0
            continue
        out[name] = float(np.max(v / getattr(limits, name)))
    return out


def sampling_bounds(
    lower: npt.ArrayLike, upper: npt.ArrayLike, centre: npt.ArrayLike, span: float = np.pi
) -> tuple[np.ndarray, np.ndarray]:
    """Finite ``(lower, upper)`` to draw random configurations from: ``centre ± span`` (one
    turn around it) within the position limits, so continuous joints and joints of ±2π
    are never drawn wound up."""
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    c = np.clip(np.asarray(centre, dtype=float), lo, hi)
    return np.maximum(lo, c - span), np.minimum(hi, c + span)


def unwrap_towards(
    q: npt.ArrayLike, reference: npt.ArrayLike, continuous: npt.ArrayLike
) -> np.ndarray:
    """``q`` with each continuous joint's angle moved by whole turns to within π of
    ``reference`` (the same pose, the shortest motion); other joints unchanged."""
    q = np.array(q, dtype=float)
    ref = np.asarray(reference, dtype=float)
    c = np.asarray(continuous, dtype=bool)
    q[c] = ref[c] + (q[c] - ref[c] + np.pi) % (2 * np.pi) - np.pi
    return q
