"""Synthetic datasets drawn from the simulated Stretch (:mod:`.generate`): what a dataset holds
(:mod:`.config`), one recorded session (:mod:`.session`), the protocol's episodes
(:mod:`.episodes`) and each split's wrench distribution (:mod:`.report`). Part of the harness
side: it drives the simulator, and nothing in the library imports it."""
