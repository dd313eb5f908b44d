"""What the command line and the report say about the arm: inferred names, mount, home, limits.

A third-party arm is read, not configured (:mod:`mjcost.sim.arm_model`): the user must be able
to see what was inferred and what was assumed. :func:`arm_lines` gives the printed lines (one
for the limits when any are mjcost's defaults), :func:`arm_metrics` the ``"arm"`` entry of
metrics.json.
"""

from __future__ import annotations

from typing import Any

from mjcost.plan.planner import PlanOutcome
from mjcost.plan.scenario import World
from mjcost.sim.arm_model import DEFAULT_LIMITS
from mjcost.sim.limits import DERIVATIVES, JointLimits

__all__ = ["arm_lines", "arm_metrics"]


def _sources(limits: JointLimits) -> dict[str, str]:
    return {d: limits.source(d) for d in DERIVATIVES}


def arm_lines(world: World, limits: JointLimits, *, start_given: bool = False) -> list[str]:
    """One-line statements about a user arm (none for the built-in arm with its own limits)."""
    lines = []
    sc, scene = world.scenario, world.scene
    if sc.arm_path is not None:
        inferred = [k for k, v in (("ee site", sc.ee_site), ("joints", sc.arm_joints)) if v is None]
        lines.append(
            f"arm {sc.arm_path}: end effector {scene.arm.ee_site!r}, joints "
            f"{', '.join(scene.arm.joints)}"
            + (f" ({' and '.join(inferred)} inferred)" if inferred else "")
        )
        held = world.arm_info.get("not_planned_joints") or []
        if held:
            lines.append(f"not arm joints (held at qpos0): {', '.join(held)}")
        mount, home = world.arm_info.get("mount", {}), world.arm_info.get("home", {})
        if mount:
            lines.append(f"arm mounted {mount['reason']}")
        if home and not start_given:
            lines.append(f"home: {home['reason']}")
    defaulted = [d for d, s in _sources(limits).items() if "default" in s]
    if defaulted:
        hinge = dict(zip(DERIVATIVES, DEFAULT_LIMITS["hinge"], strict=True))
        values = ", ".join(f"{d} {hinge[d]:g}" for d in defaulted)
        lines.append(
            f"limits: the arm file gives no {'/'.join(defaulted)} limits; using mjcost's "
            f"conservative defaults ({values} rad/s^n per hinge joint; see docs/your-arm.md)"
        )
    return lines


def arm_metrics(world: World, outcome: PlanOutcome, *, start_given: bool = False) -> dict[str, Any]:
    """The ``"arm"`` entry of metrics.json: names (and which were inferred), mount, home,
    start, continuous joints and where each kind of limit came from."""
    sc, scene, lim = world.scenario, world.scene, outcome.limits
    return {
        "model": sc.arm_path or "builtin",
        "ee_site": scene.arm.ee_site,
        "joints": list(scene.arm.joints),
        "inferred": [
            k for k, v in (("ee_site", sc.ee_site), ("joints", sc.arm_joints)) if v is None
        ]
        if sc.arm_path is not None
        else [],
        **world.arm_info,
        "start": {
            "source": "command line" if start_given else "home",
            "q": [float(v) for v in outcome.optimized[0]],
        },
        "limits_source": {"position": "model", **_sources(lim)},
    }
