"""mjcost: MuJoCo scenes, costmaps, CHOMP planning, validation and rendering around learned radii."""

from mjcost.glbackend import configure_gl_backend as _configure_gl_backend

# MuJoCo picks its OpenGL backend when first imported: default to headless EGL (or OSMesa)
# before any mjcost module imports mujoco, unless the user set MUJOCO_GL.
_configure_gl_backend()

__all__: list[str] = []
