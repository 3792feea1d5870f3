"""The configuration stretch_body needs before it can even be imported, checked first so a
missing piece is a clear :class:`~robot_io.RobotConnectionError` rather than stretch_body's
``KeyError`` or ``sys.exit(1)``.

stretch_body loads the robot's parameters when its modules are imported: it reads
``$HELLO_FLEET_PATH/$HELLO_FLEET_ID/stretch_configuration_params.yaml`` and
``stretch_user_params.yaml`` and exits the process when the directory or a file is missing.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping

from ..types import RobotConnectionError

#: The two parameter files stretch_body reads from the robot's fleet directory.
FLEET_FILES: tuple[str, ...] = ("stretch_configuration_params.yaml", "stretch_user_params.yaml")


def fleet_directory(environ: Mapping[str, str] | None = None) -> Path:
    """The robot's fleet directory (``$HELLO_FLEET_PATH/$HELLO_FLEET_ID``), checked to hold both
    parameter files; raises :class:`~robot_io.RobotConnectionError` naming what is missing."""
    env = os.environ if environ is None else environ
    for var in ("HELLO_FLEET_PATH", "HELLO_FLEET_ID"):
        if not env.get(var):
            raise RobotConnectionError(
                f"{var} is not set: stretch_body needs HELLO_FLEET_PATH (the folder of robot "
                "configurations, usually ~/stretch_user) and HELLO_FLEET_ID (the robot's serial, "
                "e.g. stretch-se3-3000); Hello Robot's setup puts both in ~/.bashrc")
    root = Path(env["HELLO_FLEET_PATH"]).expanduser()
    fleet = root / env["HELLO_FLEET_ID"]
    if not fleet.is_dir():
        raise RobotConnectionError(
            f"the robot's calibration directory {fleet} does not exist (HELLO_FLEET_PATH={root}, "
            f"HELLO_FLEET_ID={env['HELLO_FLEET_ID']}): stretch_body would exit the process here")
    for name in FLEET_FILES:
        if not (fleet / name).is_file():
            raise RobotConnectionError(
                f"{fleet / name} is missing: stretch_body needs both {' and '.join(FLEET_FILES)} "
                "(RE1 robots: run RE1_migrate_params.py from stretch_factory)")
    return fleet
