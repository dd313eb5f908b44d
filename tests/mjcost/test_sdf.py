"""Static signed distance field: exact values from trimesh, interpolation, gradient, cache."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjcost.sim.sdf import build_static_sdf, static_geom_ids

_XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1"/>
    <body name="table" pos="0.5 0 0.4"><geom type="box" size="0.3 0.4 0.02"/></body>
    <body name="link" pos="0 0 1"><joint type="hinge"/><geom type="capsule" size="0.05 0.2"/></body>
    <body name="ghost" pos="0 0 1.5"><geom type="sphere" size="0.1" contype="0" conaffinity="0"/></body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def sdf(tmp_path_factory):
    m = mujoco.MjModel.from_xml_string(_XML)
    geoms = static_geom_ids(m)
    assert [m.geom(g).name or m.body(m.geom_bodyid[g]).name for g in geoms] == ["floor", "table"]
    cache = tmp_path_factory.mktemp("sdf")
    return (
        build_static_sdf(
            m, geoms, [-0.4, -0.6, 0.0], [1.2, 0.6, 1.0], spacing=0.04, cache_dir=cache
        ),
        m,
        geoms,
        cache,
    )


def test_values_match_the_exact_distance(sdf) -> None:
    grid, *_ = sdf
    pts = np.array(
        [[0.5, 0.0, 0.50], [0.5, 0.0, 0.43], [0.0, 0.0, 0.30], [0.5, 0.1, 0.41], [1.0, 0.0, 0.7]]
    )
    d, _ = grid.query(pts)
    # above the table top (z = 0.42), 0.3 m above the floor but 0.215 m from the table's edge,
    # inside the top (negative), and beside the table.
    expected = [0.08, 0.01, np.hypot(0.2, 0.08), -0.01, np.hypot(0.2, 0.28)]
    assert np.allclose(d, expected, atol=2e-3)


def test_gradient_matches_finite_differences(sdf, rng) -> None:
    grid, *_ = sdf
    p = rng.uniform([-0.3, -0.5, 0.05], [1.1, 0.5, 0.95], size=(300, 3))
    _, g = grid.query(p)
    eps = 1e-6
    fd = np.stack(
        [(grid.query(p + eps * e)[0] - grid.query(p - eps * e)[0]) / (2 * eps) for e in np.eye(3)],
        axis=-1,
    )
    assert np.allclose(g, fd, atol=1e-6)


def test_grid_is_cached_on_disk(sdf, monkeypatch) -> None:
    grid, m, geoms, cache = sdf
    import mjcost.sim.sdf as mod

    monkeypatch.setattr(mod, "_signed_distance", lambda *a, **k: pytest.fail("recomputed"))
    again = build_static_sdf(
        m, geoms, [-0.4, -0.6, 0.0], [1.2, 0.6, 1.0], spacing=0.04, cache_dir=cache
    )
    assert np.array_equal(again.values, grid.values)


def test_primitives_in_closed_form_match_their_meshes(rng) -> None:
    """Box, plane, sphere, capsule and cylinder (turned, off the origin) in closed form agree
    with trimesh's distance to the meshes :func:`geom_mesh` makes of them (to tessellation)."""
    import trimesh

    from mjcost.sim.sdf import _primitive_distance, geom_mesh

    xml = """
    <mujoco><worldbody>
      <geom type="box" size="0.2 0.1 0.05" pos="0.3 0 0.2" euler="10 20 30"/>
      <geom type="plane" size="1 1 0.1" pos="0 0 -0.5" euler="0 5 0"/>
      <geom type="sphere" size="0.12" pos="-0.3 0.2 0.1"/>
      <geom type="capsule" size="0.06 0.15" pos="0 -0.3 0.1" euler="40 0 15"/>
      <geom type="cylinder" size="0.1 0.2" pos="-0.2 -0.2 -0.1" euler="0 30 60"/>
    </worldbody></mujoco>
    """
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    for g in range(m.ngeom):
        mesh = geom_mesh(m, d, g)
        lo, hi = mesh.bounds
        pts = rng.uniform(lo - 0.15, hi + 0.15, size=(400, 3))
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            pts = rng.uniform([-0.8, -0.8, -0.9], [0.8, 0.8, -0.2], size=(400, 3))
        exact = _primitive_distance(m, d, g, pts)
        assert exact is not None
        ref = -trimesh.proximity.signed_distance(mesh, pts)
        assert np.abs(exact - ref).max() < 3e-3, mujoco.mjtGeom(m.geom_type[g]).name
        assert (exact < 0).any() and (exact > 0).any()  # points inside and outside were tried
