"""Simulated validation: agreement with the planner, contact with the costmap, reports."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from irl.data.synth import reach_recording
from mjcost.check.config import ValidationConfig
from mjcost.check.validate import (
    QUERY_NAMES,
    ValidationResult,
    validate_trajectories,
    validate_trajectory,
    validation_report,
    write_validation,
)
from mjcost.errors import InvalidParameterError
from mjcost.plan.planner import PlanningProblem, trajectory_metrics
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import ArmConfig, build_scene, model_path

_RADIUS = 0.6  # [m] large enough that r's retargeted reach (the initial trajectory) enters it


def _problem(arm: ArmConfig | None = None, n: int = 16) -> PlanningProblem:
    rec = reach_recording(n_frames=60)
    placement = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, placement)
    scene = build_scene(_RADIUS, placement=placement, arm=arm)
    return PlanningProblem(scene, replay, replay.time_grid(n))


@pytest.fixture(scope="module")
def planned() -> tuple[PlanningProblem, dict[str, ValidationResult]]:
    problem = _problem()
    plan = problem.plan()
    results = validate_trajectories(problem, {"initial": plan.initial, "optimized": plan.optimized})
    return problem, results


def test_kinematic_clearance_at_the_waypoints_is_the_planners(planned) -> None:
    problem, results = planned
    for r in results.values():
        wp = r.waypoint_frames
        np.testing.assert_array_equal(r.times[wp], problem.times)
        np.testing.assert_array_equal(r.q_ref[wp], r.waypoints)
        per_waypoint = problem.evaluate(r.waypoints).fields["costmap"].distance.min(axis=1)
        np.testing.assert_allclose(r.clearance_kinematic[wp], per_waypoint, rtol=0, atol=1e-12)
        metrics = trajectory_metrics(problem, r.waypoints)
        assert r.summary["waypoint_min_clearance_m"] == pytest.approx(
            metrics["min_clearance_m"], abs=1e-12
        )
        assert r.summary["kinematic_max_penetration_m"] >= metrics["max_penetration_m"] - 1e-12
        # between waypoints the dense grid can only find lower values
        assert r.summary["kinematic_min_clearance_m"] <= r.summary["waypoint_min_clearance_m"]


def test_a_clear_plan_is_tracked_closely_without_contact(planned) -> None:
    _, results = planned
    r = results["optimized"]
    assert r.mode == "dynamic" and r.note == ""
    assert r.summary["waypoint_min_clearance_m"] > 0  # the planner cleared it
    assert r.tracking_error.max() < 0.02  # [rad] servo tracking with velocity feedforward
    assert r.tracking_error.max() > 0  # it is a simulation, not a copy of the plan
    # simulated clearance differs from the plan by the tracking error only: millimetres
    np.testing.assert_allclose(r.clearance_sim, r.clearance_kinematic, atol=0.005)
    assert r.summary["simulated_max_penetration_m"] <= r.penetration_tolerance
    assert r.summary["within_tolerance"]
    np.testing.assert_array_equal(r.contact_force[r.geom_clearance_sim > 1e-4], 0.0)


def test_a_penetrating_plan_meets_the_soft_costmap_and_is_pushed_out(planned) -> None:
    _, results = planned
    r = results["initial"]
    assert r.summary["kinematic_max_penetration_m"] > 0.05
    # force only while the arm's geoms overlap the sphere (not always then: while the servos
    # pull the arm out of it faster than the contact would push, the contact force is zero)
    pushing = r.contact_force > 0
    assert r.contact_force.max() > 10.0  # [N]
    assert np.all(r.geom_clearance_sim[pushing] < 1e-4)
    assert r.summary["max_contact_force_n"] == pytest.approx(r.contact_force.max())
    # the soft contact pushes the arm back towards the boundary: less penetration than planned
    assert r.penetration_sim.max() < 0.8 * r.penetration_kinematic.max()
    assert r.tracking_error.max() > 0.05  # the push is visible as tracking error
    assert not r.summary["within_tolerance"]
    assert r.summary["simulated_time_penetrating_s"] == pytest.approx(
        np.count_nonzero(r.clearance_sim < 0) * r.timestep
    )


def test_cylinder_baseline_and_query_costs_are_recorded_every_frame(planned) -> None:
    problem, results = planned
    r = results["optimized"]
    n_frames = len(r.times)
    assert set(r.query_us) == set(QUERY_NAMES)
    for name, us in r.query_us.items():
        assert us.shape == (n_frames,) and np.all(us > 0), name
        assert r.summary["query_us_per_frame"][name]["median"] == pytest.approx(np.median(us))
    # the simulated cylinder clearance of the kinematic copy equals the batch computation
    kin = validate_trajectory(
        problem, r.waypoints, label="k", config=ValidationConfig(mode="kinematic")
    )
    np.testing.assert_allclose(
        kin.cylinder_clearance_sim, kin.cylinder_clearance_kinematic, atol=1e-12
    )
    np.testing.assert_allclose(kin.clearance_sim, kin.clearance_kinematic, atol=1e-12)
    np.testing.assert_array_equal(kin.tracking_error, 0.0)
    assert r.summary["cylinder_min_clearance_m"] == pytest.approx(
        r.cylinder_clearance_kinematic.min()
    )


def test_validation_json_and_plots(planned, tmp_path: Path) -> None:
    problem, results = planned
    files = write_validation(tmp_path / "val", problem, results)
    assert set(files) == {"validation", "clearance", "contact_force", "query_cost"}
    report = json.loads(files["validation"].read_text())
    assert list(report["trajectories"]) == ["initial", "optimized"]
    for label, entry in report["trajectories"].items():
        agree = entry["agreement"]
        assert agree["abs_difference_m"] <= 1e-12
        assert agree["planner_min_clearance_m"] == pytest.approx(
            trajectory_metrics(problem, results[label].waypoints)["min_clearance_m"]
        )
        frames = entry["frames"]
        assert len(frames["clearance_sim_m"]) == len(results[label].times)
        np.testing.assert_allclose(
            frames["clearance_sim_m"], results[label].clearance_sim, atol=1e-6
        )
    cost = report["query_cost_us_per_frame"]
    assert cost["cylinder_over_sphere_points"] == pytest.approx(
        cost["cylinder_points"]["median"] / cost["sphere_points"]["median"]
    )
    assert cost["frames"] == sum(len(r.times) for r in results.values())
    assert report == json.loads(json.dumps(validation_report(problem, results)))
    for name in ("clearance", "contact_force", "query_cost"):
        image = iio.imread(files[name])
        assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 600
        assert image[..., :3].std() > 10, name


def _arm_without_actuators(tmp_path: Path) -> ArmConfig:
    xml = model_path("arm7.xml").read_text()
    start, end = xml.index("<actuator>"), xml.index("</actuator>") + len("</actuator>")
    xml = xml[:start] + xml[end:]
    xml = xml.replace('ctrl="0 0 0 -1.5708 0 1.5708 -0.7853"', "")
    path = tmp_path / "arm_no_actuators.xml"
    path.write_text(xml)
    return ArmConfig(path, "ee", tuple(f"joint{i}" for i in range(1, 8)))


def test_an_arm_without_servos_is_played_back_kinematically(tmp_path: Path) -> None:
    problem = _problem(_arm_without_actuators(tmp_path), n=8)
    Q = problem.line(problem.scene.home_q, problem.scene.home_q + 0.2)
    config = ValidationConfig(max_timestep=0.02)
    r = validate_trajectory(problem, Q, label="line", config=config)
    assert r.mode == "kinematic"
    assert "no position actuator" in r.note and "arm/joint1" in r.note
    np.testing.assert_array_equal(r.q_sim, r.q_ref)
    assert r.summary["note"] == r.note
    with pytest.raises(InvalidParameterError, match="cannot simulate the arm dynamically"):
        validate_trajectory(problem, Q, config=ValidationConfig(mode="dynamic"))


def test_bad_input_is_rejected_with_the_valid_choices(planned) -> None:
    problem, _ = planned
    with pytest.raises(InvalidParameterError, match="valid choices: auto, dynamic, kinematic"):
        ValidationConfig(mode="physics")
    with pytest.raises(InvalidParameterError, match="valid choices: cubic, linear"):
        ValidationConfig(interpolation="spline")
    with pytest.raises(InvalidParameterError, match="penetration_tolerance"):
        ValidationConfig(penetration_tolerance=-0.01)
    with pytest.raises(InvalidParameterError, match=r"\(16, 7\) array"):
        validate_trajectory(problem, np.zeros((5, 7)))
    with pytest.raises(InvalidParameterError, match="no trajectory"):
        validate_trajectories(problem, {})
