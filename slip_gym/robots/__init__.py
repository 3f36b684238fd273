"""Robot descriptions read by both the simulator (MuJoCo) and the controller (Placo)."""

from slip_gym.robots import g1

__all__ = ["g1"]
