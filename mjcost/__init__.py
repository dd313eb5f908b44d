"""mjcost: MuJoCo scenes, costmaps, CHOMP planning, validation and rendering around learned radii."""

__all__: list[str] = []
