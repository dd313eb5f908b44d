"""Choosing MuJoCo's OpenGL backend for off-screen rendering (no MuJoCo import here).

MuJoCo's Python bindings read the ``MUJOCO_GL`` environment variable once, when ``mujoco`` is
first imported, and an unknown value makes that import fail. So the default has to be set before
anything imports ``mujoco``: :mod:`mjcost`'s package ``__init__`` calls
:func:`configure_gl_backend`, which keeps a value the user set and otherwise picks ``egl`` when
``libEGL`` loads (headless, works with Mesa on a CPU), else ``osmesa`` when ``libOSMesa`` loads
(software rendering), else ``egl`` (rendering then fails with :class:`RenderBackendError`
naming the packages to install).

A loadable library does not guarantee a working context (no EGL device, a broken driver), and
once MuJoCo has created one kind of context in a process it cannot switch to another. So
commands that render call :func:`ensure_render_backend` before importing MuJoCo: when mjcost
chose the backend, it tries EGL and then OSMesa in a short-lived subprocess and keeps the first
that renders.
"""

from __future__ import annotations

import ctypes
import logging
import os
import subprocess
import sys
from collections.abc import Callable, MutableMapping

from mjcost.errors import RenderBackendError

__all__ = [
    "GL_BACKENDS",
    "RENDER_BACKEND_FIX",
    "check_gl_backend",
    "choose_render_backend",
    "configure_gl_backend",
    "default_gl_backend",
    "ensure_render_backend",
    "library_loads",
    "probe_gl_backend",
]

#: ``MUJOCO_GL`` values MuJoCo accepts on Linux (``glfw``/``glx`` need a display).
GL_BACKENDS: tuple[str, ...] = ("egl", "osmesa", "glfw", "glx")

#: How to fix a missing backend; part of every :class:`RenderBackendError` message.
RENDER_BACKEND_FIX = (
    "Off-screen rendering needs an OpenGL library: install EGL/Mesa "
    "(Debian/Ubuntu: sudo apt-get install libegl1 libgl1-mesa-dri) and use MUJOCO_GL=egl "
    "(the default), or use software rendering with MUJOCO_GL=osmesa "
    "(sudo apt-get install libosmesa6)."
)

_EGL_LIBS = ("libEGL.so.1", "libEGL.so")
_OSMESA_LIBS = ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so")
# Values MuJoCo's gl_context accepts besides the backend names (they mean "the default").
_MUJOCO_ALIASES = ("", "enable", "enabled", "on", "true", "1", "disable", "disabled", "off")
# Render one small image in a fresh interpreter: proves the backend works end to end.
_PROBE = (
    "import mujoco\n"
    'm = mujoco.MjModel.from_xml_string(\'<mujoco><worldbody><geom size="0.1"/></worldbody>'
    "</mujoco>')\n"
    "r = mujoco.Renderer(m, 16, 16)\n"
    "d = mujoco.MjData(m)\n"
    "mujoco.mj_forward(m, d)\n"
    "r.update_scene(d)\n"
    "r.render()\n"
    "r.close()\n"
)
_state = {"chosen_by_mjcost": False}


def library_loads(names: tuple[str, ...]) -> bool:
    """Whether any of the shared libraries ``names`` can be loaded (``dlopen``)."""
    for name in names:
        try:
            ctypes.CDLL(name)
        except OSError:
            continue
        return True
    return False


def default_gl_backend() -> str:
    """``"egl"`` if libEGL loads, else ``"osmesa"`` if libOSMesa loads, else ``"egl"``."""
    if sys.platform != "linux":
        return "glfw"  # macOS and Windows render off-screen through their own contexts
    if library_loads(_EGL_LIBS):
        return "egl"
    if library_loads(_OSMESA_LIBS):
        return "osmesa"
    return "egl"


def check_gl_backend(value: str) -> str:
    """Return ``value`` normalised, or raise if MuJoCo would refuse it.

    Raises:
        RenderBackendError: Not a value MuJoCo accepts; the message lists the valid ones.
    """
    v = value.strip().lower()
    if (
        v in GL_BACKENDS
        or v in _MUJOCO_ALIASES
        or (sys.platform != "linux" and v in ("cgl", "wgl"))
    ):
        return v
    raise RenderBackendError(
        f"MUJOCO_GL={value!r} is not an OpenGL backend MuJoCo knows; valid choices: "
        f"{', '.join(GL_BACKENDS)}. {RENDER_BACKEND_FIX}"
    )


def configure_gl_backend(environ: MutableMapping[str, str] | None = None) -> str:
    """Set ``MUJOCO_GL`` to :func:`default_gl_backend` unless the user set it; return its value.

    Has an effect only before ``mujoco`` is imported (MuJoCo reads the variable at import).
    """
    env = os.environ if environ is None else environ
    if "MUJOCO_GL" not in env and "mujoco" not in sys.modules:
        env["MUJOCO_GL"] = default_gl_backend()
        if environ is None:
            _state["chosen_by_mjcost"] = True
    return env.get("MUJOCO_GL", "")


def probe_gl_backend(backend: str, *, timeout: float = 60.0) -> tuple[bool, str]:
    """Render a 16x16 image with ``MUJOCO_GL=backend`` in a subprocess.

    Returns:
        ``(works, reason)``: reason is the last line of the subprocess's error output.
    """
    env = dict(os.environ, MUJOCO_GL=backend)
    env.pop("PYOPENGL_PLATFORM", None)  # MuJoCo sets it to match the backend
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE],
            check=False,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return False, f"no image after {timeout:.0f} s"
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    return proc.returncode == 0, (lines[-1] if lines else f"exit code {proc.returncode}")


def choose_render_backend(
    probe: Callable[[str], tuple[bool, str]] = probe_gl_backend,
    candidates: tuple[str, ...] = ("egl", "osmesa"),
) -> str:
    """The first of ``candidates`` for which ``probe`` renders.

    Raises:
        RenderBackendError: None works; the message gives each backend's failure and the fix.
    """
    reasons = []
    for backend in candidates:
        works, reason = probe(backend)
        if works:
            return backend
        reasons.append(f"MUJOCO_GL={backend}: {reason}")
    raise RenderBackendError(
        "no off-screen OpenGL backend works (" + "; ".join(reasons) + "). " + RENDER_BACKEND_FIX
    )


def ensure_render_backend(probe: Callable[[str], tuple[bool, str]] = probe_gl_backend) -> str:
    """Make sure rendering will find a working backend; call before MuJoCo is imported.

    A ``MUJOCO_GL`` the user set is only checked for validity (their choice is kept). When
    mjcost picked the backend and MuJoCo is not imported yet, EGL and then OSMesa are probed
    (:func:`choose_render_backend`) and ``MUJOCO_GL`` is set to the first that works.

    Returns:
        The ``MUJOCO_GL`` value in effect.

    Raises:
        RenderBackendError: An invalid ``MUJOCO_GL``, or no backend works.
    """
    value = check_gl_backend(os.environ.get("MUJOCO_GL", ""))
    if not _state["chosen_by_mjcost"] or "mujoco" in sys.modules:
        return value
    backend = choose_render_backend(probe)
    os.environ["MUJOCO_GL"] = backend
    return backend


# PyOpenGL (imported by MuJoCo's EGL/OSMesa backends) announces at INFO level that its optional
# C accelerator is missing; that is harmless and would clutter every command's output.
logging.getLogger("OpenGL.acceleratesupport").setLevel(logging.WARNING)
