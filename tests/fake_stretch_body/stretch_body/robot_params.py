"""Loads the robot's parameters at import, as stretch_body's does: exits the process when the
fleet directory is missing (here also when the fake is told to)."""

import os
import sys

from . import _fake

if _fake.settings().import_exit or not os.path.isdir(
        os.path.join(os.environ["HELLO_FLEET_PATH"], os.environ["HELLO_FLEET_ID"])):
    print("Calibration directory missing. Please contact Hello Robot Support")
    sys.exit(1)


class RobotParams:
    """Parameter access (the fake keeps its parameters on each device)."""
