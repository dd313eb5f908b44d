"""Atomic writes: all or nothing, previous content kept on failure, normal permissions."""

from __future__ import annotations

import os
import stat

import pytest

from irl.io import atomic_path, atomic_write_json, atomic_write_text


def test_failure_keeps_the_previous_file(tmp_path) -> None:
    target = tmp_path / "out.json"
    atomic_write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash")
    assert target.read_text().strip() == '{\n  "a": 1\n}'
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary left behind


def test_outputs_get_umask_permissions(tmp_path) -> None:
    umask = os.umask(0o022)
    try:
        path = atomic_write_text(tmp_path / "r.md", "x")
    finally:
        os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_json_rejects_nan(tmp_path) -> None:
    with pytest.raises(ValueError):
        atomic_write_json(tmp_path / "x.json", {"v": float("nan")})
    assert not (tmp_path / "x.json").exists()


def test_stale_temporaries_of_dead_writers_are_removed_live_ones_kept(tmp_path) -> None:
    import os
    import subprocess
    import sys

    from irl.io import _owner, atomic_path, remove_stale_temporaries

    with atomic_path(tmp_path / "a.png") as tmp:
        assert f".~{_owner()}~." in tmp.name  # the temporary names its writer
        host = _owner().rsplit("-", 1)[0]
        dead = subprocess.Popen([sys.executable, "-c", "pass"])
        dead.wait()
        stale = tmp_path / "sub" / f".b.~{host}-{dead.pid}~.x1.png"
        stale.parent.mkdir()
        stale.write_bytes(b"")
        other = tmp_path / ".c.png"  # not ours: never touched
        other.write_bytes(b"")
        assert remove_stale_temporaries(tmp_path) == [stale]
        assert tmp.exists() and other.exists() and os.getpid() > 0
