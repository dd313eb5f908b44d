"""MJCF models shipped with mjcost (arm, human, scene)."""
