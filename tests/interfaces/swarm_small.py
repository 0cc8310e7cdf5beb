"""The small team of the interface tests (3 x 3 robots, 2 s episodes: within the 8.5 s
window of the smoke-sized fields of tests/conftest.py)."""

from windswarm.swarm.config import SwarmConfig

SMALL_SWARM = SwarmConfig(n=9, k=4, episode_steps=30)
