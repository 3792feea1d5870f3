"""Report the signatures and status layouts of the stretch_body classes the driver uses, as JSON
on stdout: ``--real DIR`` for the installed wheel (its hardware imports stubbed, a fleet
directory made in DIR from the wheel's own templates), ``--fake DIR`` for tests/fake_stretch_body
(on PYTHONPATH). Exit status 3 (with the reason) when no real stretch_body is installed.
Run by tests/test_stretch_driver.py in a subprocess, so neither package leaks into the tests."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import inspect
import json
import os
import sys
import types

#: (module, class, methods) whose signatures the fake must share with stretch_body.
CLASSES: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("robot", "Robot", ("__init__", "startup", "stop", "get_status", "push_command", "is_homed")),
    ("prismatic_joint", "PrismaticJoint", ("__init__", "move_to", "move_by", "set_velocity", "push_command")),
    ("lift", "Lift", ("__init__", "move_to", "move_by", "set_velocity")),
    ("arm", "Arm", ("__init__", "move_to", "move_by", "set_velocity")),
    ("base", "Base", ("__init__", "translate_by", "rotate_by", "set_translate_velocity", "set_rotational_velocity",
                      "set_velocity", "reset_odometry")),
    ("stepper", "Stepper", ("__init__", "current_to_effort_pct", "effort_pct_to_current")),
    ("end_of_arm", "EndOfArm", ("__init__", "move_to", "move_by", "set_velocity", "get_joint")),
    ("dynamixel_X_chain", "DynamixelXChain", ("__init__",)),
    ("dynamixel_hello_XL430", "DynamixelHelloXL430", ("__init__", "move_to", "move_by", "set_velocity",
                                                      "get_soft_motion_limits")),
    ("wrist_yaw", "WristYaw", ("__init__",)),
    ("wrist_pitch", "WristPitch", ("__init__",)),
    ("wrist_roll", "WristRoll", ("__init__",)),
    ("stretch_gripper", "StretchGripper", ("__init__", "move_to", "move_by", "set_velocity", "pct_to_world_rad",
                                          "world_rad_to_pct")),
    ("pimu", "Pimu", ("__init__", "runstop_event_trigger", "runstop_event_reset")),
    ("device", "Device", ("__init__",)),
)
#: Methods the driver calls that its list above names on a base class only.
DRIVER_CALLS: tuple[str, ...] = ("dynamixel_hello_XL430.DynamixelHelloXL430.quick_stop",)
STEPPER_MODES = ("MODE_SAFETY", "MODE_FREEWHEEL", "MODE_HOLD", "MODE_POS_PID", "MODE_VEL_PID", "MODE_POS_TRAJ",
                 "MODE_VEL_TRAJ", "MODE_CURRENT", "MODE_POS_TRAJ_INCR", "MODE_POS_TRAJ_WAYPOINT")
#: Imports of stretch_body that need hardware libraries or are not its dependencies here.
STUBBED = {"pyrealsense2", "serial", "aioserial", "dynamixel_sdk", "psutil", "chime", "meshio", "click", "cv2",
           "pyaudio", "drawnow", "inputs", "rerun"}


class _StubModule(types.ModuleType):
    """Any attribute is a class that accepts anything (enough for import-time use)."""

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        value = type(name, (), {"__init__": lambda self, *a, **k: None,
                                "__getattr__": lambda self, n: (lambda *a, **k: None)})
        setattr(self, name, value)
        return value


class _StubFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname, path, target=None):
        if fullname.split(".")[0] in STUBBED:
            return importlib.machinery.ModuleSpec(fullname, self, is_package=True)
        return None

    def create_module(self, spec):
        module = _StubModule(spec.name)
        module.__path__ = []
        return module

    def exec_module(self, module):
        if module.__name__ == "dynamixel_sdk.robotis_def":  # star-imported names used at import time
            for i, name in enumerate(("COMM_SUCCESS", "COMM_PORT_BUSY", "COMM_TX_FAIL", "COMM_RX_FAIL",
                                      "COMM_TX_ERROR", "COMM_RX_WAITING", "COMM_RX_TIMEOUT", "COMM_RX_CORRUPT",
                                      "COMM_NOT_AVAILABLE")):
                setattr(module, name, -1000 - i)


def _fleet(directory: str, real: bool) -> None:
    fleet_id = "stretch-se3-0000"
    os.makedirs(os.path.join(directory, fleet_id), exist_ok=True)
    os.environ["HELLO_FLEET_PATH"], os.environ["HELLO_FLEET_ID"] = directory, fleet_id
    config, user = {"robot": {}}, {"robot": {}}
    if real:  # the wheel's own SE3 templates, read without importing the package
        import yaml

        origin = importlib.util.find_spec("stretch_body.robot_params_SE3").origin
        ns: dict = {}
        exec(compile(open(origin).read(), origin, "exec"), ns)  # noqa: S102 - the wheel's own parameter module
        config, user = ns["configuration_params_template"], ns["user_params_template"]
        for name, data in (("stretch_configuration_params.yaml", config), ("stretch_user_params.yaml", user)):
            with open(os.path.join(directory, fleet_id, name), "w") as f:
                yaml.safe_dump(data, f)
    else:
        for name in ("stretch_configuration_params.yaml", "stretch_user_params.yaml"):
            open(os.path.join(directory, fleet_id, name), "w").close()


def _public_methods() -> dict[str, str]:
    """Every public method (and ``__init__``) of each class in :data:`CLASSES`, inherited ones
    included: ``module.Class.method`` -> its signature."""
    out = {}
    for module, cls, _ in CLASSES:
        c = getattr(importlib.import_module(f"stretch_body.{module}"), cls)
        for name, member in inspect.getmembers(c, callable):
            if (name == "__init__" or not name.startswith("_")) and not inspect.isclass(member):
                try:
                    out[f"{module}.{cls}.{name}"] = str(inspect.signature(member))
                except (TypeError, ValueError):
                    out[f"{module}.{cls}.{name}"] = "<no signature>"
    return out


def _signatures() -> dict[str, str]:
    out = {}
    for module, cls, methods in CLASSES:
        c = getattr(importlib.import_module(f"stretch_body.{module}"), cls)
        for m in methods:
            out[f"{module}.{cls}.{m}"] = str(inspect.signature(getattr(c, m)))
    for path in DRIVER_CALLS:
        module, cls, m = path.split(".")
        out[path] = str(inspect.signature(getattr(getattr(importlib.import_module(f"stretch_body.{module}"), cls), m)))
    stepper = importlib.import_module("stretch_body.stepper").Stepper
    for mode in STEPPER_MODES:
        out[f"stepper.Stepper.{mode}"] = repr(getattr(stepper, mode))
    return out


def _devices(real: bool) -> dict[str, object]:
    if real:
        from stretch_body.arm import Arm
        from stretch_body.base import Base
        from stretch_body.lift import Lift
        from stretch_body.stretch_gripper import StretchGripper
        from stretch_body.wrist_pitch import WristPitch
        from stretch_body.wrist_yaw import WristYaw

        return {"lift": Lift(), "arm": Arm(), "base": Base(), "wrist_pitch": WristPitch(), "wrist_yaw": WristYaw(),
                "stretch_gripper": StretchGripper()}
    from stretch_body.robot import Robot

    r = Robot()
    return {"lift": r.lift, "arm": r.arm, "base": r.base, **{k: r.end_of_arm.motors[k] for k in
                                                             ("wrist_pitch", "wrist_yaw", "stretch_gripper")}}


def _status_keys(real: bool) -> dict[str, list[str]]:
    d = _devices(real)
    keys = {name: sorted(dev.status) for name, dev in d.items()}
    keys["lift.motor"] = sorted(d["lift"].status["motor"])
    keys["base.left_wheel"] = sorted(d["base"].status["left_wheel"])
    return keys


def main(argv: list[str]) -> int:
    mode, directory = argv[1], argv[2]
    real = mode == "--real"
    if importlib.util.find_spec("stretch_body") is None:
        print("the real stretch_body wheel is not installed (pip install --no-deps hello-robot-stretch-body)")
        return 3
    if real:
        sys.meta_path.insert(0, _StubFinder())
    _fleet(directory, real)
    origin = importlib.util.find_spec("stretch_body").origin
    print(json.dumps({"origin": origin, "signatures": _signatures(), "public_methods": _public_methods(),
                      "status_keys": _status_keys(real)}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
