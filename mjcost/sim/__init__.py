"""The simulated world: the MuJoCo scene, the replayed person, distances and the static SDF, IK and joint limits."""
