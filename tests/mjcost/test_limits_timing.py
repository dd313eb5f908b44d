"""Joint limits from the arm model, the executed timing under them, and the verdict's order."""

from __future__ import annotations

import numpy as np
import pytest

from mjcost.errors import InvalidParameterError, ModelError
from mjcost.plan.timing import time_parameterize
from mjcost.plan.verdict import PlanChecks, PlanStatus, judge
from mjcost.sim.limits import NUMERIC_FIELDS, JointLimits, arm_joint_limits, read_joint_limits
from mjcost.sim.scene import ArmConfig

PANDA_VEL = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
PANDA_ACC = [15, 7.5, 10, 12.5, 15, 20, 20]
PANDA_JERK = [7500, 3750, 5000, 6250, 7500, 10000, 10000]


def test_the_builtin_arm_carries_the_pandas_published_limits() -> None:
    lim = arm_joint_limits(ArmConfig.builtin())
    assert lim.names == tuple(f"joint{i}" for i in range(1, 8))
    np.testing.assert_allclose(lim.velocity, PANDA_VEL)
    np.testing.assert_allclose(lim.acceleration, PANDA_ACC)
    np.testing.assert_allclose(lim.jerk, PANDA_JERK)
    assert lim.lower[3] == pytest.approx(-3.0718) and lim.upper[5] == pytest.approx(3.7525)


def test_overrides_take_one_value_or_one_per_joint_and_refuse_bad_ones() -> None:
    lim = arm_joint_limits(ArmConfig.builtin())
    assert np.all(lim.override(velocity=1.0).velocity == 1.0)
    per = lim.override(jerk=list(range(1, 8)))
    np.testing.assert_allclose(per.jerk, range(1, 8))
    np.testing.assert_allclose(per.velocity, PANDA_VEL)  # the rest unchanged
    for bad in (0.0, -1.0, float("inf"), float("nan"), [1.0, 2.0]):
        with pytest.raises(InvalidParameterError, match="velocity_limit"):
            lim.override(velocity=bad)


def _arm_file(tmp_path, numerics: str):
    import mujoco

    xml = f"""<mujoco><worldbody><body><joint name="a" axis="0 0 1" range="-1 1"/>
    <geom size="0.1"/><body pos="0 0 0.2"><joint name="b" axis="0 1 0"/><geom size="0.1"/>
    </body></body></worldbody><custom>{numerics}</custom></mujoco>"""
    path = tmp_path / "arm.xml"
    path.write_text(xml)
    return mujoco.MjModel.from_xml_path(str(path))


def test_a_user_arm_reads_its_own_numerics_by_file_joint_order(tmp_path) -> None:
    vel = NUMERIC_FIELDS["velocity"]
    m = _arm_file(tmp_path, f'<numeric name="{vel}" data="3 4"/>')
    lim = read_joint_limits(m, ["b", "a"])
    np.testing.assert_allclose(lim.velocity, [4, 3])
    assert np.all(np.isinf(lim.acceleration)) and lim.upper[0] == np.inf
    bad = _arm_file(tmp_path, f'<numeric name="{vel}" data="3"/>')
    with pytest.raises(ModelError, match="one per"):
        read_joint_limits(bad, ["a"])


def _limits(v: float = 2.0, a: float = 10.0, j: float = 5000.0, n: int = 2) -> JointLimits:
    return JointLimits(
        tuple("ab"[:n]),
        np.full(n, -10.0),
        np.full(n, 10.0),
        np.full(n, v),
        np.full(n, a),
        np.full(n, j),
    )


def test_a_path_too_fast_for_the_limits_takes_longer_and_then_respects_them() -> None:
    t = np.linspace(0.0, 0.4, 64)  # a 0.4 s clip asking for ~5 rad/s
    Q = np.c_[np.linspace(0, 2, 64), np.sin(np.linspace(0, np.pi, 64))]
    lim = _limits()
    naive_speed = float(np.max(np.abs(np.diff(Q, axis=0)) / np.diff(t)[:, None]))
    assert naive_speed > 2.0  # the recording's timing breaks the limit
    timing = time_parameterize(t, Q, lim)
    r = timing.ratios(lim)
    assert timing.stretch > 2.0
    assert max(r.values()) <= 1.0 + 1e-9
    assert np.allclose(timing.spline(timing.waypoint_times), Q, atol=1e-6)
    _, _, qd, _ = timing.dense()
    assert np.allclose(qd[[0, -1]], 0.0)  # rest to rest


def test_a_slow_path_keeps_the_recordings_pace() -> None:
    t = np.linspace(0.0, 4.0, 64)
    Q = np.c_[np.linspace(0, 0.5, 64), np.linspace(0, -0.3, 64)]
    timing = time_parameterize(t, Q, _limits())
    assert timing.method == "toppra"
    assert 1.0 <= timing.stretch < 1.1  # only starting and stopping at rest cost time


def test_the_verdict_names_the_first_failure() -> None:
    ok = PlanChecks(True, 0, 0, 0, 0.001, 0.01, 0.0, 0.05, 0.0, 0.9, 0.9, 0.1)
    assert judge(ok).success and judge(ok).reason == "ok"
    cases = [
        ({"finite": False}, PlanStatus.FAILED),
        ({"start_penetration_m": 0.01}, PlanStatus.INFEASIBLE),
        ({"base_penetration_m": 0.01}, PlanStatus.INFEASIBLE),
        ({"goal_error_m": 0.02}, PlanStatus.GOAL_UNREACHABLE),
        ({"min_static_clearance_m": -0.001}, PlanStatus.IN_COLLISION),
        ({"max_penetration_m": 0.0005}, PlanStatus.IN_COSTMAP),
        ({"velocity_ratio": 1.01}, PlanStatus.LIMITS_EXCEEDED),
        ({"jerk_ratio": float("nan")}, PlanStatus.LIMITS_EXCEEDED),
        ({"goal_error_m": 0.5, "max_penetration_m": 0.1}, PlanStatus.GOAL_UNREACHABLE),
    ]
    import dataclasses

    for change, status in cases:
        v = judge(dataclasses.replace(ok, **change))
        assert v.status is status and not v.success, (change, v)
        assert v.reason != "ok"
