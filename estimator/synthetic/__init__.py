"""Synthetic datasets drawn from the simulated Stretch (:mod:`.generate`). Part of the harness
side: it drives the simulator, and nothing in the library imports it."""
