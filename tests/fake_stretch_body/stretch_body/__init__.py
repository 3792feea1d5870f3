"""A fake ``stretch_body`` for the tests: the module, class and method names, signatures and
status dict layout of Hello Robot's stretch_body 0.7.31, with the motion simulated by a
:class:`robot_io.sim.MockStretch` (``_fake`` holds the test-only controls; nothing else here exists
in the real package)."""

__version__ = "0.7.31+fake"
