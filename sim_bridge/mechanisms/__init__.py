"""Mechanism kinds of the simulated home, one module each (see sim_bridge.world)."""
